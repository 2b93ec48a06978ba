# One doctest executable with every suite; files mirror the library's layout.
file(GLOB OPD_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/kernel/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/optimizer/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/oracle/*.cpp)
add_executable(opd_tests main.cpp ${OPD_TEST_SOURCES})
target_include_directories(opd_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Small meshes and polygons for the domain readers and restricted cells.
target_compile_definitions(opd_tests PRIVATE OPD_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_link_libraries(opd_tests PRIVATE opd::kernel opd::optimizer doctest::doctest opd_warnings)
include(doctest)
# ctest runs suites side by side; OpenMP threads that spin while waiting
# would then fight over the cores, so they sleep instead.
doctest_discover_tests(opd_tests PROPERTIES ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)

if(OPD_BUILD_APPS)
  add_subdirectory(apps)
endif()
