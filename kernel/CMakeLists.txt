# The kernel: four libraries, each depending only on those before it
# (docs/architecture.md):
#   opd::geometry     points, domains, power cells, the diagram (Eigen only)
#   opd::fields       scalar fields: built-ins, formulas (muparser, private)
#   opd::integration  quadrature, best fits, the energy and its gradient
#   opd::io           domain specs and the polygon / mesh file readers
# opd::kernel is all four (what a vendoring user links).
#
# Each library has include/ (its contract headers, installed), internal/
# (headers the later libraries and the tests may use, never installed) and
# src/. tests/check_layering.py, run by ctest, fails on an include that goes
# against this order.

# Internal headers are seen in the build tree only.
function(opd_kernel_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(opd_${name} ${ARG_SOURCES})
  add_library(opd::${name} ALIAS opd_${name})
  set_target_properties(opd_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(opd_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/${name}/include> $<INSTALL_INTERFACE:include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${name}/src)
  add_library(opd_${name}_internal INTERFACE)
  target_include_directories(opd_${name}_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/${name}/internal)
  target_link_libraries(opd_${name} PUBLIC ${ARG_PUBLIC_DEPS}
                        PRIVATE $<BUILD_INTERFACE:opd_${name}_internal> $<BUILD_INTERFACE:opd_warnings> ${ARG_PRIVATE_DEPS})
  # Clip and orientation signs must not depend on whether the compiler fuses
  # a*b+c into an FMA (voro++ built with -march=native produced overlapping cells).
  target_compile_options(opd_${name} PRIVATE -ffp-contract=off)
  # We parallelize over cells; Eigen's own OpenMP GEMM would nest inside that.
  target_compile_definitions(opd_${name} PRIVATE EIGEN_DONT_PARALLELIZE)
endfunction()

file(GLOB OPD_GEOMETRY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/geometry/src/*.cpp)
opd_kernel_library(geometry SOURCES ${OPD_GEOMETRY_SOURCES} PUBLIC_DEPS Eigen3::Eigen)
if(OPD_WITH_OPENMP)
  target_link_libraries(opd_geometry PUBLIC OpenMP::OpenMP_CXX)
endif()

file(GLOB OPD_FIELDS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fields/src/*.cpp)
if(NOT OPD_WITH_MUPARSER)
  list(FILTER OPD_FIELDS_SOURCES EXCLUDE REGEX "formula_field\\.cpp$")
endif()
opd_kernel_library(fields SOURCES ${OPD_FIELDS_SOURCES} PUBLIC_DEPS opd::geometry
                   PRIVATE_DEPS $<BUILD_INTERFACE:opd_geometry_internal>)
if(OPD_WITH_MUPARSER)
  target_link_libraries(opd_fields PRIVATE muparser::muparser)
  # formula_field.h declares FormulaField only when this is set.
  target_compile_definitions(opd_fields PUBLIC OPD_WITH_MUPARSER=1)
endif()

file(GLOB OPD_INTEGRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/src/*.cpp)
opd_kernel_library(integration SOURCES ${OPD_INTEGRATION_SOURCES} PUBLIC_DEPS opd::geometry opd::fields
                   PRIVATE_DEPS $<BUILD_INTERFACE:opd_geometry_internal> $<BUILD_INTERFACE:opd_fields_internal>)

file(GLOB OPD_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/src/*.cpp)
opd_kernel_library(io SOURCES ${OPD_IO_SOURCES} PUBLIC_DEPS opd::geometry opd::fields
                   PRIVATE_DEPS $<BUILD_INTERFACE:opd_geometry_internal> PNG::PNG)

# Later libraries, tests and benches that need internal headers link this.
add_library(opd_kernel_internal INTERFACE)
target_link_libraries(opd_kernel_internal INTERFACE opd_geometry_internal opd_fields_internal
                      opd_integration_internal opd_io_internal)

add_library(opd_kernel INTERFACE)
add_library(opd::kernel ALIAS opd_kernel)
set_target_properties(opd_kernel PROPERTIES EXPORT_NAME kernel)
target_link_libraries(opd_kernel INTERFACE opd::geometry opd::fields opd::integration opd::io)
