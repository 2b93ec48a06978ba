# The two commands of the README. Both install what is missing (Debian packages,
# through apt-get, only when absent), configure a Release build and build it.
BUILD ?= build
JOBS ?= $(shell nproc)
# python3-meshio and python3-vtk9: the CLI tests read the mesh files back with them.
PACKAGES = cmake make g++ libeigen3-dev liblbfgspp-dev doctest-dev libmuparser-dev \
           libcli11-dev nlohmann-json3-dev python3 python3-meshio python3-vtk9
SUDO := $(shell [ "$$(id -u)" -eq 0 ] || echo sudo)
OPD = $(BUILD)/apps/opd
EXAMPLE = $(BUILD)/example

.PHONY: run test test-sanitize build deps bench clean

# The default mesh: 100x^2+y^2 on [-1,1]^2, 1000 sites (about a minute on 2 cores).
run: build
	$(OPD) mesh -o $(EXAMPLE)
	@echo "picture: $(EXAMPLE)/mesh.svg (cells coloured by error; open it in a web browser)"
	@echo "also: $(EXAMPLE)/fitted.svg (the fitted function), $(EXAMPLE)/cells.vtu (ParaView), $(EXAMPLE)/report.json"

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The whole suite again under AddressSanitizer + UndefinedBehaviorSanitizer
# (any report fails the test), in its own build tree.
SANITIZE_BUILD ?= build-sanitize
test-sanitize: deps
	cmake -S . -B $(SANITIZE_BUILD) -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS=-O1 \
	  -DOPD_SANITIZE=ON -DOPD_BUILD_BENCH=OFF
	cmake --build $(SANITIZE_BUILD) -j $(JOBS)
	cd $(SANITIZE_BUILD) && ctest --output-on-failure -j $(JOBS)

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS)

deps:
	@missing=""; for p in $(PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "Installing missing packages:$$missing"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi

# Bench targets print their tables; voro++ (Debian package) is compared when present.
bench: build
	$(BUILD)/bench/bench_cells

clean:
	rm -rf $(BUILD) $(SANITIZE_BUILD)
