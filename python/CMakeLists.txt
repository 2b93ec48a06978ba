# The Python module `opd` (docs/python.md): the extension opd._opd (pybind11)
# plus the pure-Python package python/opd/, laid out together in
# ${CMAKE_CURRENT_BINARY_DIR}/opd so that PYTHONPATH=<build>/python imports it
# from the build tree (the tests do); `pip install ./python` (setup.py) builds
# the same target through CMake and installs the same files.
pybind11_add_module(opd_python MODULE
  src/module.cpp src/py_field.cpp src/calls.cpp src/save.cpp)
set_target_properties(opd_python PROPERTIES
  OUTPUT_NAME _opd
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/opd)
target_link_libraries(opd_python PRIVATE opd::kernel opd::optimizer opd_app_outputs opd_warnings)
target_compile_definitions(opd_python PRIVATE OPD_VERSION="${PROJECT_VERSION}")

# The package's Python files next to the extension, copied again whenever
# one changes.
file(GLOB OPD_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/opd/*.py)
set(OPD_PYTHON_COPIES)
foreach(file ${OPD_PYTHON_FILES})
  get_filename_component(name ${file} NAME)
  set(copy ${CMAKE_CURRENT_BINARY_DIR}/opd/${name})
  add_custom_command(OUTPUT ${copy} COMMAND ${CMAKE_COMMAND} -E copy ${file} ${copy} DEPENDS ${file})
  list(APPEND OPD_PYTHON_COPIES ${copy})
endforeach()
add_custom_target(opd_python_files ALL DEPENDS ${OPD_PYTHON_COPIES})
add_dependencies(opd_python opd_python_files)

if(OPD_BUILD_TESTS AND OPD_BUILD_APPS)
  # One ctest test per pytest file (ctest -j runs them side by side); each
  # compares the module against the command line build/apps/opd.
  file(GLOB OPD_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test ${OPD_PYTHON_TESTS})
    get_filename_component(name ${test} NAME_WE)
    add_test(NAME python_${name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test})
    set_tests_properties(python_${name} PROPERTIES
      ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};OPD_CLI=$<TARGET_FILE:opd>;OMP_WAIT_POLICY=PASSIVE;PYTHONDONTWRITEBYTECODE=1"
      LABELS python)
  endforeach()
endif()
