add_executable(opd main.cpp cells_command.cpp energy_command.cpp mesh_command.cpp sites_csv.cpp atomic_file.cpp)
target_link_libraries(opd PRIVATE opd::kernel opd::optimizer CLI11::CLI11 nlohmann_json::nlohmann_json opd_warnings)
target_compile_definitions(opd PRIVATE OPD_VERSION="${PROJECT_VERSION}")
