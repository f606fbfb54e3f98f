# cmake --install build [--prefix P] (default /usr/local), and the Debian package (cpack -G DEB,
# scripts/package.sh). The layout, every path relative to P:
#   bin/ftstune                                 the command line
#   LIBDIR/libftstune.so.*                      the controller (ftstune::ftstune, C and C++ API)
#   LIBDIR/ftstune/libftstune_batch_*.so        the SIMD kernels (private: bin/ftstune and the
#                                               Python module find them through a relative RPATH)
#   include/ftstune/controller.h, .hpp          the public headers
#   LIBDIR/cmake/ftstune/, LIBDIR/pkgconfig/ftstune.pc
#   lib/python3/dist-packages/ftstune*.so, .pyi the Python module (Debian's layout)
#   share/ftstune/problems/, share/ftstune/data/ the example problems and the paper's data
# Nothing refers to the build or source tree: the command line and the module find the
# default problem in share/ftstune next to themselves (cli/command.cpp, source_file).
include(CMakePackageConfigHelpers)

set(FTSTUNE_PRIVATE_LIBDIR ${CMAKE_INSTALL_LIBDIR}/ftstune)
set(FTSTUNE_DATA_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/ftstune)
set(FTSTUNE_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ftstune)

# RPATHs relative to the binary ($ORIGIN), so an install can move
function(ftstune_relative_rpath target from_dir)
  file(RELATIVE_PATH rel "/p/${from_dir}" "/p/${FTSTUNE_PRIVATE_LIBDIR}")
  set_target_properties(${target} PROPERTIES INSTALL_RPATH "$ORIGIN/${rel}")
endfunction()
ftstune_relative_rpath(ftstune ${CMAKE_INSTALL_BINDIR})
ftstune_relative_rpath(ftstune_shared ${CMAKE_INSTALL_LIBDIR})

install(TARGETS ftstune RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(isa IN LISTS FTSTUNE_SIMD_KERNELS)
  install(TARGETS ftstune_batch_${isa} LIBRARY DESTINATION ${FTSTUNE_PRIVATE_LIBDIR})
endforeach()
install(TARGETS ftstune_shared EXPORT ftstuneTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES include/ftstune/controller.h include/ftstune/controller.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ftstune)
install(EXPORT ftstuneTargets NAMESPACE ftstune:: DESTINATION ${FTSTUNE_CMAKE_INSTALL_DIR})
configure_package_config_file(cmake/ftstuneConfig.cmake.in ${CMAKE_BINARY_DIR}/ftstuneConfig.cmake
                              INSTALL_DESTINATION ${FTSTUNE_CMAKE_INSTALL_DIR}
                              PATH_VARS CMAKE_INSTALL_INCLUDEDIR FTSTUNE_DATA_INSTALL_DIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/ftstuneConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/ftstuneConfig.cmake ${CMAKE_BINARY_DIR}/ftstuneConfigVersion.cmake
        DESTINATION ${FTSTUNE_CMAKE_INSTALL_DIR})
file(RELATIVE_PATH FTSTUNE_PC_TO_PREFIX "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
configure_file(cmake/ftstune.pc.in ${CMAKE_BINARY_DIR}/ftstune.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/ftstune.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

file(GLOB _ftstune_problems ${PROJECT_SOURCE_DIR}/problems/*.toml)
install(FILES ${_ftstune_problems} DESTINATION ${FTSTUNE_DATA_INSTALL_DIR}/problems)
install(DIRECTORY data/ DESTINATION ${FTSTUNE_DATA_INSTALL_DIR}/data)

if(FTSTUNE_PYTHON)
  ftstune_relative_rpath(ftstune_python ${FTSTUNE_INSTALL_PYTHONDIR})
  install(TARGETS ftstune_python LIBRARY DESTINATION ${FTSTUNE_INSTALL_PYTHONDIR})
  install(FILES python/ftstune.pyi DESTINATION ${FTSTUNE_INSTALL_PYTHONDIR})
  # lib/python3/dist-packages is on Debian's sys.path under /usr only; under any other prefix
  # (/usr/local) a .pth in that prefix's lib/python3.X/dist-packages (which is on sys.path for
  # /usr/local) adds it. Not under /usr (the package): the directory is already there.
  set(_pth_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
  file(RELATIVE_PATH _pth_line "/p/${_pth_dir}" "/p/${FTSTUNE_INSTALL_PYTHONDIR}")
  file(WRITE ${CMAKE_BINARY_DIR}/python/ftstune.pth "${_pth_line}\n")
  install(CODE "
    if(NOT CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
      file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${_pth_dir}\" TYPE FILE FILES \"${CMAKE_BINARY_DIR}/python/ftstune.pth\")
    endif()")
endif()

# The Debian package: cpack -G DEB --config build/CPackConfig.cmake (scripts/package.sh)
set(CPACK_PACKAGE_NAME ftstune)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "ftstune")
set(CPACK_PACKAGE_CONTACT "ftstune developers <ftstune@users.noreply.github.com>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "tune and verify finite-time-stable tracking controllers on SE(3)")
set(CPACK_PACKAGE_DESCRIPTION
    "The ftstune command line, the controller as a library (C and C++, CMake and pkg-config) and the Python module.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # ftstune_<version>_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # Depends: from the binaries' shared libraries
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${CMAKE_BINARY_DIR}/batch)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3, python3-numpy")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "gnuplot-nox | gnuplot")
include(CPack)
