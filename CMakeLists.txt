cmake_minimum_required(VERSION 3.18)  # 3.18: unity build groups (OPD_UNITY_BUILD)
project(opd VERSION 0.1.0 LANGUAGES CXX)

# When vendored with add_subdirectory(), only the libraries are built by default.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(OPD_TOP_LEVEL ON)
else()
  set(OPD_TOP_LEVEL OFF)
endif()

option(OPD_WITH_MUPARSER "Formula input through muparser" ON)
# The suites and benches check the built-in fields against the same formulas
# through muparser, so without it only the libraries and the command line build.
if(OPD_TOP_LEVEL AND OPD_WITH_MUPARSER)
  set(OPD_FORMULA_TARGETS ON)
else()
  set(OPD_FORMULA_TARGETS OFF)
endif()
option(OPD_BUILD_APPS "Build the opd command line" ${OPD_TOP_LEVEL})
option(OPD_BUILD_TESTS "Build the doctest suites (needs OPD_WITH_MUPARSER)" ${OPD_FORMULA_TARGETS})
option(OPD_BUILD_BENCH "Build the bench targets (needs OPD_WITH_MUPARSER)" ${OPD_FORMULA_TARGETS})
if((OPD_BUILD_TESTS OR OPD_BUILD_BENCH) AND NOT OPD_WITH_MUPARSER)
  message(FATAL_ERROR "opd: the tests and benches need formulas: configure with -DOPD_WITH_MUPARSER=ON, "
                      "or with -DOPD_BUILD_TESTS=OFF -DOPD_BUILD_BENCH=OFF")
endif()
option(OPD_WITH_OPENMP "Parallelize over cells with OpenMP" ON)
option(OPD_NATIVE "Compile for this machine's CPU (-march=native); binaries may not run elsewhere" OFF)
option(OPD_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(OPD_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang only; see `make fuzz`)" OFF)
option(OPD_INSTALL "Install rules: libraries, headers and the opd package config" ${OPD_TOP_LEVEL})
option(OPD_UNITY_BUILD "Compile the command line's CLI11 files, and the test suites, as a few unity files (faster full builds, slower rebuilds of one file)" ON)

# The Python module `opd` (python/, pybind11): on when pybind11 and the Python
# headers are found. The interpreter is Debian's /usr/bin/python3 unless
# Python_EXECUTABLE says otherwise (a pyenv python3 on PATH has no numpy).
if(OPD_TOP_LEVEL)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python of the opd module")
  endif()
  find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
# Not in the sanitizer and fuzz trees (an instrumented module needs its
# runtime preloaded into Python); save() needs the apps' writers.
if(Python_FOUND AND pybind11_FOUND AND OPD_BUILD_APPS AND NOT OPD_SANITIZE AND NOT OPD_FUZZ)
  set(OPD_PYTHON_DEFAULT ON)
else()
  set(OPD_PYTHON_DEFAULT OFF)
endif()
option(OPD_BUILD_PYTHON "Build the Python module opd (needs pybind11-dev, python3-dev)" ${OPD_PYTHON_DEFAULT})
if(OPD_BUILD_PYTHON)
  if(NOT (Python_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "opd: OPD_BUILD_PYTHON needs pybind11 and the Python headers: "
                        "sudo apt-get install pybind11-dev python3-dev python3-numpy")
  endif()
  if(NOT OPD_BUILD_APPS)
    message(FATAL_ERROR "opd: OPD_BUILD_PYTHON needs OPD_BUILD_APPS (MeshResult.save uses the apps' file writers)")
  endif()
  # The static libraries end up in a shared module. Without interposition
  # (nothing here is meant to be replaced at load time) -fPIC keeps the
  # inlining of the non-PIC build, for the command line's speed.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(OpdDependencies)

add_library(opd_warnings INTERFACE)
target_compile_options(opd_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(OPD_NATIVE)
  target_compile_options(opd_warnings INTERFACE -march=native)
endif()
if(OPD_SANITIZE)
  target_compile_options(opd_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(opd_warnings INTERFACE -fsanitize=address,undefined)
endif()

if(OPD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "opd: OPD_FUZZ needs clang++ (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Every object gets coverage instrumentation and the sanitizers; only the harnesses
  # link libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(kernel)
# The fuzz-only tree (`make fuzz`) needs the kernel alone.
if(NOT OPD_FUZZ OR OPD_BUILD_APPS OR OPD_BUILD_TESTS OR OPD_BUILD_BENCH)
  add_subdirectory(optimizer)
  add_subdirectory(mesh)
endif()
if(OPD_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(OPD_INSTALL AND TARGET opd_optimizer)  # not in the kernel-only fuzz tree
  include(OpdInstall)
endif()
if(OPD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OPD_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(OPD_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(OPD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
