# Bench targets print their tables; they are not tests (see README "Bench").
# Their shared helpers, compiled once for the three that use them.
add_library(opd_bench_common OBJECT bench_common.cpp)
target_link_libraries(opd_bench_common PRIVATE opd::kernel opd_warnings opd_kernel_internal)
add_executable(bench_cells bench_cells.cpp)
target_link_libraries(bench_cells PRIVATE opd_bench_common opd::kernel opd_warnings opd_kernel_internal)
add_executable(bench_energy bench_energy.cpp)
target_link_libraries(bench_energy PRIVATE opd_bench_common opd::kernel opd_warnings opd_kernel_internal)
add_executable(bench_paper bench_paper.cpp)
target_link_libraries(bench_paper PRIVATE opd_bench_common opd::optimizer opd_warnings opd_kernel_internal)
# The Fig. 11 model's mesh (data/bracket.msh).
target_compile_definitions(bench_paper PRIVATE OPD_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../data")
# Soak: the optimizer on a few hundred random problems, each result checked (README "Robustness").
add_executable(bench_soak bench_soak.cpp)
target_link_libraries(bench_soak PRIVATE opd::optimizer opd_warnings opd_kernel_internal)
# opd against CGAL's regular triangulation + dual cells, on the same points:
# only when CGAL is installed (Debian libcgal-dev); nothing else links CGAL.
find_package(CGAL QUIET)
if(CGAL_FOUND)
  add_executable(bench_cgal bench_cgal.cpp)
  target_link_libraries(bench_cgal PRIVATE opd_bench_common opd::kernel opd_warnings CGAL::CGAL)
endif()
# Images as target functions: OPD against CVT in PSNR (docs/fields-from-data.md).
add_executable(bench_image bench_image.cpp)
target_link_libraries(bench_image PRIVATE opd::optimizer opd_warnings opd_kernel_internal)
