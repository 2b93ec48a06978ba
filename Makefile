# The two commands of the README. Both install what is missing (Debian packages,
# through apt-get, only when absent), configure a Release build and build it.
BUILD ?= build
JOBS ?= $(shell nproc)
# python3-meshio and python3-vtk9: the CLI tests read the mesh files back with them.
# The Python module (python/, docs/python.md): python3-dev and pybind11-dev build it,
# python3-numpy is its array type, python3-pytest runs its tests, python3-setuptools,
# python3-pip and python3-venv install it (pip install --no-build-isolation ./python);
# python3-tqdm draws its progress bar, python3-matplotlib its opd.plot (both optional).
# libpng-dev: image fields (docs/fields-from-data.md); locales: the comma-decimal test.
PACKAGES = cmake make g++ locales libeigen3-dev liblbfgspp-dev doctest-dev libmuparser-dev \
           libcli11-dev nlohmann-json3-dev libpng-dev python3 python3-meshio python3-vtk9 \
           python3-dev pybind11-dev python3-numpy python3-pytest python3-setuptools python3-pip \
           python3-venv python3-tqdm python3-matplotlib
SUDO := $(shell [ "$$(id -u)" -eq 0 ] || echo sudo)
OPD = $(BUILD)/apps/opd
EXAMPLE = $(BUILD)/example

# Installs the Debian packages of $(1) that are missing (apt-get, only when some are).
install_missing = missing=""; for p in $(1); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "Installing missing packages:$$missing"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi

.PHONY: run test test-sanitize fuzz build deps deps-sanitize deps-fuzz deps-bench bench clean

# The default mesh: 100x^2+y^2 on [-1,1]^2, 1000 sites (about a minute on 2 cores).
run: build
	$(OPD) mesh -o $(EXAMPLE)
	@echo "picture: $(EXAMPLE)/mesh.svg (cells coloured by error; open it in a web browser)"
	@echo "also: $(EXAMPLE)/fitted.svg (the fitted function), $(EXAMPLE)/cells.vtu (ParaView), $(EXAMPLE)/report.json"

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The doctest suites again under AddressSanitizer + UndefinedBehaviorSanitizer
# (any report fails the test), in their own tree, built to fit CI's 20 minutes
# (measured on 2 cores: gcc -O1 -g took 14 min to build it, the whole CI 31):
# clang, line tables only, the libraries as unity files of 4 (both cores busy);
# the command line is left out (its parsers are fuzzed under the same
# sanitizers, below; test_cli.sh runs it in the Release tree), and the heaviest
# cases run smaller (tests/test_support.h, kSanitized).
SANITIZE_BUILD ?= build-sanitize
SANITIZE_PACKAGES = clang libclang-rt-14-dev libomp-14-dev
deps-sanitize:
	@$(call install_missing,$(SANITIZE_PACKAGES))

test-sanitize: deps deps-sanitize
	cmake -S . -B $(SANITIZE_BUILD) -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
	  "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -gline-tables-only -Wno-pass-failed" \
	  -DOPD_SANITIZE=ON -DOPD_BUILD_APPS=OFF -DOPD_BUILD_BENCH=OFF \
	  -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=4
	cmake --build $(SANITIZE_BUILD) -j $(JOBS)
	cd $(SANITIZE_BUILD) && ctest --output-on-failure -j $(JOBS)

# libFuzzer harnesses (tests/fuzz) for the parsers a user reaches: formulas, sites CSV, data-field files,
# domain specs. clang with ASan+UBSan, in its own tree; each harness runs FUZZ_SECONDS
# on the committed seeds (tests/fuzz/corpus/NAME, never written to). New inputs go to
# build-fuzz/corpus/NAME, crashes to build-fuzz/artifacts/. Any finding fails.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 30
# CI must not turn red by chance: a fixed seed and an execution cap make each run
# the same prefix of one deterministic search (checked clean locally), provided
# nothing else varies between runs: no corpus reloads on a timer (-reload=0), and
# no address-space randomization (setarch -R, where permitted), since traced
# pointer comparisons feed addresses into the mutations. Longer local hunts:
# make fuzz FUZZ_RUNS=-1 FUZZ_SEED=0 FUZZ_SECONDS=600.
FUZZ_RUNS ?= 20000
FUZZ_SEED ?= 1
FUZZ_NO_ASLR := $(shell setarch -R true 2>/dev/null && echo setarch -R)
FUZZ_HARNESSES = formula sites_csv domain_spec polygon_reader mesh_reader data_field
FUZZ_PACKAGES = clang libclang-rt-14-dev
deps-fuzz:
	@$(call install_missing,$(FUZZ_PACKAGES))

fuzz: deps deps-fuzz
	cmake -S . -B $(FUZZ_BUILD) -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
	  "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -gline-tables-only" -DOPD_FUZZ=ON -DOPD_WITH_OPENMP=OFF \
	  -DOPD_BUILD_TESTS=OFF -DOPD_BUILD_APPS=OFF -DOPD_BUILD_BENCH=OFF -DOPD_INSTALL=OFF \
	  -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=4
	cmake --build $(FUZZ_BUILD) -j $(JOBS)
	@mkdir -p $(FUZZ_BUILD)/artifacts
	@for h in $(FUZZ_HARNESSES); do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$h; \
	  echo "fuzz_$$h: $(FUZZ_SECONDS) s"; \
	  $(FUZZ_NO_ASLR) $(FUZZ_BUILD)/tests/fuzz/fuzz_$$h -max_total_time=$(FUZZ_SECONDS) -runs=$(FUZZ_RUNS) -seed=$(FUZZ_SEED) \
	    -reload=0 -timeout=30 -rss_limit_mb=2048 \
	    -print_final_stats=1 -artifact_prefix=$(FUZZ_BUILD)/artifacts/$$h- \
	    $(FUZZ_BUILD)/corpus/$$h tests/fuzz/corpus/$$h 2>$(FUZZ_BUILD)/fuzz_$$h.log \
	    || { tail -n 60 $(FUZZ_BUILD)/fuzz_$$h.log; exit 1; }; \
	  grep -E "^(#[0-9]+.*DONE|stat::number_of_executed_units)" $(FUZZ_BUILD)/fuzz_$$h.log; \
	done

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS)

deps:
	@$(call install_missing,$(PACKAGES))

# Bench targets print their tables; voro++ (Debian package) is compared when present,
# and build/bench/bench_cgal (opd against CGAL) exists when libcgal-dev is installed.
# `make bench` installs both (comparison only: no library links them), then prints the
# README's headline tables (about 10 minutes on 2 cores).
BENCH_PACKAGES = voro++ libcgal-dev
deps-bench:
	@$(call install_missing,$(BENCH_PACKAGES))

bench: deps-bench build
	$(BUILD)/bench/bench_cells --runs 3
	$(BUILD)/bench/bench_cgal --runs 3 --min-n 100000 --max-n 1000000

clean:
	rm -rf $(BUILD) $(SANITIZE_BUILD) $(FUZZ_BUILD)
