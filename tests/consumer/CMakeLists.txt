# A tiny project that uses opd the two ways the README promises:
#   cmake -S . -B b -DOPD_SOURCE_DIR=/path/to/opd     (add_subdirectory)
#   cmake -S . -B b -DCMAKE_PREFIX_PATH=/opd/prefix   (find_package after cmake --install)
cmake_minimum_required(VERSION 3.16)
project(opd_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)

set(OPD_SOURCE_DIR "" CACHE PATH "opd's source tree: vendor it with add_subdirectory instead of find_package")
if(OPD_SOURCE_DIR)
  add_subdirectory(${OPD_SOURCE_DIR} opd)
else()
  find_package(opd 0.1 REQUIRED)
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE opd::kernel opd::optimizer opd::mesh)
