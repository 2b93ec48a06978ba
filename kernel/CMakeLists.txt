file(GLOB OPD_KERNEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT OPD_WITH_MUPARSER)
  list(FILTER OPD_KERNEL_SOURCES EXCLUDE REGEX "formula_field\\.cpp$")
endif()
add_library(opd_kernel ${OPD_KERNEL_SOURCES})
add_library(opd::kernel ALIAS opd_kernel)
set_target_properties(opd_kernel PROPERTIES EXPORT_NAME kernel)
target_include_directories(opd_kernel PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(opd_kernel PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:opd_warnings>)
# Clip and orientation signs must not depend on whether the compiler fuses a*b+c
# into an FMA (see DESIGN.md: voro++ with -march=native produced overlapping cells).
target_compile_options(opd_kernel PRIVATE -ffp-contract=off)
# We parallelize over cells; Eigen's own OpenMP GEMM would nest inside that and
# spin-wait on its partner thread (measured: 68% of a loaded run in LBFGSpp's
# small subspace products).
target_compile_definitions(opd_kernel PRIVATE EIGEN_DONT_PARALLELIZE)
if(OPD_WITH_OPENMP)
  target_link_libraries(opd_kernel PUBLIC OpenMP::OpenMP_CXX)
endif()
if(OPD_WITH_MUPARSER)
  target_link_libraries(opd_kernel PUBLIC muparser::muparser)
  target_compile_definitions(opd_kernel PUBLIC OPD_WITH_MUPARSER=1)
endif()
