# The output writers of `opd mesh -o DIR` (mesh analysis, VTU / OBJ / OFF,
# the SVG pictures), a library of their own so that the Python module's
# save() (python/) writes the same files with the same code.
add_library(opd_app_outputs STATIC
  mesh_analysis.cpp mesh_files.cpp
  vtu_writer.cpp obj_off_writer.cpp polytope_faces.cpp colormap.cpp svg_canvas.cpp svg_mesh.cpp svg_cutaway.cpp svg_histograms.cpp
  data_field_outputs.cpp)
target_include_directories(opd_app_outputs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(opd_app_outputs PUBLIC opd::kernel opd::optimizer opd::mesh nlohmann_json::nlohmann_json
                      PRIVATE opd_warnings opd_kernel_internal)

add_executable(opd
  main.cpp commands.cpp
  cells_command.cpp energy_command.cpp mesh_command.cpp metrics_command.cpp presets_command.cpp
  presets.cpp progress.cpp interrupt.cpp threads.cpp run_checks.cpp sites_csv.cpp)
target_link_libraries(opd PRIVATE opd_app_outputs opd::kernel opd::optimizer opd::mesh CLI11::CLI11 nlohmann_json::nlohmann_json opd_warnings opd_kernel_internal)
# CLI11 (2.1, header-only) is compiled again, at -O3, in every file that
# includes it: 20 s of a trivial app, most of it code generation, which a
# precompiled header would not save. The seven files that include it build as
# one unity file: Release, 55 s of CPU instead of 190 s (two unity files took
# 84 s together). The other files (output writers, mesh analysis) form a
# second one: 20 s instead of 67 s, mostly headers parsed once instead of 15 times.
if(OPD_UNITY_BUILD)
  set_target_properties(opd opd_app_outputs PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  get_target_property(opd_app_sources opd SOURCES)
  set_source_files_properties(${opd_app_sources} PROPERTIES UNITY_GROUP output)
  get_target_property(opd_output_sources opd_app_outputs SOURCES)
  set_source_files_properties(${opd_output_sources} PROPERTIES UNITY_GROUP output)
  set_source_files_properties(main.cpp commands.cpp cells_command.cpp presets_command.cpp
                              mesh_command.cpp energy_command.cpp metrics_command.cpp
                              PROPERTIES UNITY_GROUP cli)
endif()
include(GNUInstallDirs)
target_compile_definitions(opd PRIVATE OPD_VERSION="${PROJECT_VERSION}"
  OPD_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  OPD_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/opd")
