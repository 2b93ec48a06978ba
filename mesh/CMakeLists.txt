# opd::mesh: conforming polytopal meshes from power diagrams, their checks and writers.
file(GLOB OPD_MESH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(opd_mesh ${OPD_MESH_SOURCES})
add_library(opd::mesh ALIAS opd_mesh)
set_target_properties(opd_mesh PROPERTIES EXPORT_NAME mesh)
target_include_directories(opd_mesh PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(opd_mesh PUBLIC opd::kernel opd::optimizer
  PRIVATE $<BUILD_INTERFACE:opd_kernel_internal> $<BUILD_INTERFACE:opd_warnings>)
target_compile_definitions(opd_mesh PRIVATE EIGEN_DONT_PARALLELIZE)
