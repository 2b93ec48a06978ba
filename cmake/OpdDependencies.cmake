# Every dependency is a Debian package; a missing one stops configuration with
# the package to install (`make run` installs them all).
function(opd_missing what package)
  message(FATAL_ERROR "opd: ${what} not found. Install it with: sudo apt-get install ${package}")
endfunction()

# find_package(ARGN QUIET), then requires `target` (else names the Debian package).
macro(opd_require target what package)
  find_package(${ARGN} QUIET)
  if(NOT TARGET ${target})
    opd_missing("${what}" ${package})
  endif()
endmacro()

opd_require(Eigen3::Eigen "Eigen 3" libeigen3-dev Eigen3 3.3 NO_MODULE)

find_path(LBFGSPP_INCLUDE_DIR NAMES LBFGSB.h PATH_SUFFIXES LBFGSpp/include)
if(NOT LBFGSPP_INCLUDE_DIR)
  opd_missing("LBFGSpp (LBFGSB.h)" liblbfgspp-dev)
endif()
if(NOT TARGET opd_lbfgspp)
  add_library(opd_lbfgspp INTERFACE)
  target_include_directories(opd_lbfgspp SYSTEM INTERFACE ${LBFGSPP_INCLUDE_DIR})
endif()

if(OPD_WITH_MUPARSER)
  opd_require(muparser::muparser "muparser" libmuparser-dev muparser)
endif()

# PNG images as fields (opd::io, private: image_reader.h).
find_package(PNG QUIET)
if(NOT TARGET PNG::PNG)
  opd_missing("libpng" libpng-dev)
endif()

if(OPD_WITH_OPENMP)
  find_package(OpenMP QUIET)
  if(NOT OpenMP_CXX_FOUND)
    opd_missing("OpenMP for C++" "g++ (libgomp)")
  endif()
endif()

if(OPD_BUILD_TESTS)
  opd_require(doctest::doctest "doctest" doctest-dev doctest)
endif()

if(OPD_BUILD_APPS)
  opd_require(CLI11::CLI11 "CLI11" libcli11-dev CLI11)
  opd_require(nlohmann_json::nlohmann_json "nlohmann-json" nlohmann-json3-dev nlohmann_json 3)
endif()
