# `cmake --install` puts the libraries (kernel, optimizer, mesh), their contract headers (each library's
# include/ folder; never internal/ or src/) and a package config under the
# prefix, so that another project can write
#   find_package(opd 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE opd::kernel opd::optimizer opd::mesh)
# (tests/consumer builds such a project, and one that uses add_subdirectory).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(OPD_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/opd)

install(TARGETS opd_geometry opd_fields opd_integration opd_io opd_kernel opd_optimizer opd_mesh EXPORT opdTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/kernel/geometry/include/opd ${PROJECT_SOURCE_DIR}/kernel/fields/include/opd
                  ${PROJECT_SOURCE_DIR}/kernel/integration/include/opd ${PROJECT_SOURCE_DIR}/kernel/io/include/opd
                  ${PROJECT_SOURCE_DIR}/optimizer/include/opd ${PROJECT_SOURCE_DIR}/mesh/include/opd
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
if(TARGET opd)
  install(TARGETS opd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # The model of the fig11 presets (apps/presets.cpp looks here).
  install(FILES ${PROJECT_SOURCE_DIR}/data/bracket.msh DESTINATION ${CMAKE_INSTALL_DATADIR}/opd)
endif()
install(EXPORT opdTargets NAMESPACE opd:: DESTINATION ${OPD_INSTALL_CMAKEDIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/opdConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/opdConfig.cmake INSTALL_DESTINATION ${OPD_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/opdConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/opdConfig.cmake ${PROJECT_BINARY_DIR}/opdConfigVersion.cmake
        DESTINATION ${OPD_INSTALL_CMAKEDIR})
