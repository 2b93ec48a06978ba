# libFuzzer harnesses (clang only; configured by `make fuzz` in build-fuzz/, see the
# Makefile). The whole tree is compiled with -fsanitize=fuzzer-no-link,address,undefined
# by the top-level CMakeLists when OPD_FUZZ is on; each harness links libFuzzer's main.
find_package(CLI11 QUIET)
if(NOT TARGET CLI11::CLI11)
  opd_missing("CLI11 (for the sites CSV harness)" libcli11-dev)
endif()

function(opd_fuzzer name)
  add_executable(${name} ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE opd::kernel opd_warnings opd_kernel_internal)
endfunction()

opd_fuzzer(fuzz_formula fuzz_formula.cpp)
opd_fuzzer(fuzz_domain_spec fuzz_domain_spec.cpp)
opd_fuzzer(fuzz_sites_csv fuzz_sites_csv.cpp ${PROJECT_SOURCE_DIR}/apps/sites_csv.cpp)
target_include_directories(fuzz_sites_csv PRIVATE ${PROJECT_SOURCE_DIR}/apps)
target_link_libraries(fuzz_sites_csv PRIVATE CLI11::CLI11)
opd_fuzzer(fuzz_polygon_reader fuzz_polygon_reader.cpp)
opd_fuzzer(fuzz_mesh_reader fuzz_mesh_reader.cpp)
opd_fuzzer(fuzz_data_field fuzz_data_field.cpp)
