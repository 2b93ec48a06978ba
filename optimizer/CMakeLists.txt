file(GLOB OPD_OPTIMIZER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(OPD_OPTIMIZER_SOURCES)
  add_library(opd_optimizer ${OPD_OPTIMIZER_SOURCES})
  target_link_libraries(opd_optimizer PRIVATE $<BUILD_INTERFACE:opd_warnings>)
  # LBFGSpp's products are small: Eigen's OpenMP GEMM only spin-waits (see kernel/).
  target_compile_definitions(opd_optimizer PRIVATE EIGEN_DONT_PARALLELIZE)
else()
  add_library(opd_optimizer INTERFACE)
endif()
add_library(opd::optimizer ALIAS opd_optimizer)
set_target_properties(opd_optimizer PROPERTIES EXPORT_NAME optimizer)
if(OPD_OPTIMIZER_SOURCES)
  target_include_directories(opd_optimizer PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  # LBFGSpp is header-only and only local_search.cpp includes it: no user of the
  # library needs it, so it is not part of the installed interface.
  target_link_libraries(opd_optimizer PUBLIC opd::kernel PRIVATE $<BUILD_INTERFACE:opd_lbfgspp>)
else()
  target_include_directories(opd_optimizer INTERFACE
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  target_link_libraries(opd_optimizer INTERFACE opd::kernel opd_lbfgspp)
endif()
