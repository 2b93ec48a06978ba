# One doctest executable with every suite; files mirror the library's layout.
file(GLOB OPD_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/geometry/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fields/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/integration/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/optimizer/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/oracle/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mesh/*.cpp)
add_executable(opd_tests main.cpp ${OPD_TEST_SOURCES})
# bench/: the soak schedule the soak regressions replay (bench/soak_schedule.h).
target_include_directories(opd_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/bench)
# Small meshes and polygons for the domain readers and restricted cells.
target_compile_definitions(opd_tests PRIVATE OPD_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_link_libraries(opd_tests PRIVATE opd::kernel opd::optimizer opd::mesh opd_kernel_internal opd_optimizer_internal doctest::doctest opd_warnings)
# The image suites write their PNG files through libpng directly, not through opd.
target_link_libraries(opd_tests PRIVATE PNG::PNG)
# The suites compile as two unity files, the kernel's and the others' (main.cpp,
# doctest's runner, on its own): each suite file spent seconds parsing the same
# headers, and Release took 225 s of CPU for them, 92 s as two unity files (one
# took 109 s, three 103 s). Helpers in anonymous namespaces share one namespace
# there: give them distinct names, or put shared ones in test_support.h.
if(OPD_UNITY_BUILD)
  set_target_properties(opd_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  foreach(source ${OPD_TEST_SOURCES})
    get_filename_component(dir ${source} DIRECTORY)
    get_filename_component(dir ${dir} NAME)
    if(dir MATCHES "^(geometry|fields|integration|io)$")
      set_source_files_properties(${source} PROPERTIES UNITY_GROUP kernel)
    else()
      set_source_files_properties(${source} PROPERTIES UNITY_GROUP optimizer_oracle)
    endif()
  endforeach()
endif()
include(doctest)
# doctest_discover_tests registers each case under its name, and CMake splits
# that name at ';': the case is then registered truncated, and ctest runs a
# filter that matches nothing and passes (two suites went unrun that way).
foreach(source ${OPD_TEST_SOURCES})
  file(STRINGS ${source} bad_names REGEX "TEST_CASE\\(\"[^\"]*;")
  if(bad_names)
    message(FATAL_ERROR "${source}: a TEST_CASE name contains ';' (ctest would never run it): ${bad_names}")
  endif()
endforeach()
# ctest runs suites side by side; OpenMP threads that spin while waiting
# would then fight over the cores, so they sleep instead.
doctest_discover_tests(opd_tests PROPERTIES ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)

if(OPD_BUILD_APPS)
  add_subdirectory(apps)
endif()

# Vendoring: a consumer project built against opd by add_subdirectory and by
# find_package after `cmake --install` of this build. Not in the sanitizer tree:
# it tests the build system, and its installed libraries would need the
# sanitizer runtime.
if(OPD_INSTALL AND NOT OPD_SANITIZE)
  add_test(NAME consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(consumer PROPERTIES ENVIRONMENT OMP_WAIT_POLICY=PASSIVE TIMEOUT 900)
endif()

# The libraries include one another in one direction only (docs/architecture.md).
add_test(NAME layering COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering/test_check_layering.sh ${PROJECT_SOURCE_DIR})

# The readers under a comma-decimal locale (a separate program: it sets the
# process's locale).
add_executable(opd_locale_numbers locale/locale_numbers.cpp)
target_link_libraries(opd_locale_numbers PRIVATE opd::kernel opd_warnings)
add_test(NAME locale_numbers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/locale/run.sh $<TARGET_FILE:opd_locale_numbers>)
