add_executable(opd
  main.cpp commands.cpp
  cells_command.cpp energy_command.cpp mesh_command.cpp metrics_command.cpp presets_command.cpp
  presets.cpp progress.cpp interrupt.cpp mesh_analysis.cpp mesh_files.cpp
  vtu_writer.cpp obj_off_writer.cpp polytope_faces.cpp colormap.cpp svg_canvas.cpp svg_mesh.cpp svg_cutaway.cpp svg_histograms.cpp
  sites_csv.cpp atomic_file.cpp)
target_link_libraries(opd PRIVATE opd::kernel opd::optimizer CLI11::CLI11 nlohmann_json::nlohmann_json opd_warnings)
include(GNUInstallDirs)
target_compile_definitions(opd PRIVATE OPD_VERSION="${PROJECT_VERSION}"
  OPD_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  OPD_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/opd")
