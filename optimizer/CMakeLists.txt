# opd::optimizer: the paper's driver, local search, OVT / CVT baselines, metrics.
# Depends on opd::kernel (and LBFGSpp, privately). include/ holds the contract
# headers (installed), internal/ what the tests may use too, src/ the rest.
file(GLOB OPD_OPTIMIZER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(opd_optimizer ${OPD_OPTIMIZER_SOURCES})
add_library(opd::optimizer ALIAS opd_optimizer)
set_target_properties(opd_optimizer PROPERTIES EXPORT_NAME optimizer)
add_library(opd_optimizer_internal INTERFACE)
target_include_directories(opd_optimizer_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/internal)
target_include_directories(opd_optimizer
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# LBFGSpp is header-only and only the sources include it: not part of the
# installed interface.
target_link_libraries(opd_optimizer PUBLIC opd::kernel
  PRIVATE $<BUILD_INTERFACE:opd_optimizer_internal> $<BUILD_INTERFACE:opd_kernel_internal>
          $<BUILD_INTERFACE:opd_lbfgspp> $<BUILD_INTERFACE:opd_warnings>)
# LBFGSpp's products are small: Eigen's OpenMP GEMM would only spin-wait.
target_compile_definitions(opd_optimizer PRIVATE EIGEN_DONT_PARALLELIZE)
