# Install, export, pkg-config and the Debian package (included by the top-level
# CMakeLists.txt after src/ and apps/).
#
#   <prefix>/include/kneectl/                 the core headers and kneectl.h
#   <libdir>/libkneectl.a, libkneectl.so.*    the C API (kneectl::c, kneectl::c_shared)
#   <libdir>/cmake/kneectl/                   find_package(kneectl [COMPONENTS core c])
#   <libdir>/pkgconfig/kneectl.pc             pkg-config for the C API
#   <bindir>/knee_sim, <datadir>/kneectl/config/*.yaml   with KNEECTL_BUILD_APPS
#   <bindir>/knee_tune                                  with KNEECTL_BUILD_APPS and NLopt
#   <bindir>/knee_fit                                   with KNEECTL_BUILD_APPS and Ceres
set(KNEECTL_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/kneectl)

install(DIRECTORY include/kneectl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
# One export set per component: a C program's find_package(kneectl COMPONENTS c)
# loads no Eigen (kneectl::c does not depend on kneectl::core once installed).
install(TARGETS kneectl_core EXPORT kneectlCoreTargets)
install(EXPORT kneectlCoreTargets NAMESPACE kneectl:: FILE kneectl-core-targets.cmake
  DESTINATION ${KNEECTL_INSTALL_CMAKEDIR} COMPONENT dev)
install(TARGETS kneectl_c kneectl_c_shared EXPORT kneectlCTargets
  ARCHIVE COMPONENT dev
  LIBRARY COMPONENT runtime NAMELINK_COMPONENT dev)
install(EXPORT kneectlCTargets NAMESPACE kneectl:: FILE kneectl-c-targets.cmake
  DESTINATION ${KNEECTL_INSTALL_CMAKEDIR} COMPONENT dev)
configure_package_config_file(cmake/kneectlConfig.cmake.in
  ${PROJECT_BINARY_DIR}/kneectlConfig.cmake
  INSTALL_DESTINATION ${KNEECTL_INSTALL_CMAKEDIR})
# Not ARCH_INDEPENDENT any more: the C libraries are compiled code.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/kneectlConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/kneectlConfig.cmake ${PROJECT_BINARY_DIR}/kneectlConfigVersion.cmake
  DESTINATION ${KNEECTL_INSTALL_CMAKEDIR} COMPONENT dev)

# ---- kneectl.pc -----------------------------------------------------------------
# Relocatable (prefix from ${pcfiledir}), so a staged or --prefix install works.
# Libs.private: the C++ runtime the C++ inside libkneectl.a needs when a C
# compiler links it statically (src/CMakeLists.txt: -lstdc++ -lm on Debian).
set(_kneectl_cxx_only_libs ${KNEECTL_C_RUNTIME_LIBS})
list(TRANSFORM _kneectl_cxx_only_libs PREPEND -l)
list(JOIN _kneectl_cxx_only_libs " " KNEECTL_PC_LIBS_PRIVATE)
foreach(_kneectl_dir IN ITEMS LIBDIR INCLUDEDIR)
  if(IS_ABSOLUTE "${CMAKE_INSTALL_${_kneectl_dir}}")
    set(KNEECTL_PC_${_kneectl_dir} "${CMAKE_INSTALL_${_kneectl_dir}}")
  else()
    set(KNEECTL_PC_${_kneectl_dir} "\${prefix}/${CMAKE_INSTALL_${_kneectl_dir}}")
  endif()
endforeach()
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(KNEECTL_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
else()
  file(RELATIVE_PATH _kneectl_up "/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/")
  string(REGEX REPLACE "/$" "" _kneectl_up "${_kneectl_up}")
  set(KNEECTL_PC_PREFIX "\${pcfiledir}/${_kneectl_up}")
endif()
configure_file(cmake/kneectl.pc.in ${PROJECT_BINARY_DIR}/kneectl.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/kneectl.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT dev)

# ---- knee_sim and its configurations ------------------------------------------------
if(TARGET knee_sim)
  install(TARGETS knee_sim RUNTIME COMPONENT runtime)
  install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/kneectl/config COMPONENT runtime
    FILES_MATCHING PATTERN "*.yaml" PATTERN "*.csv")
endif()
if(TARGET knee_tune)  # built only with NLopt (apps/CMakeLists.txt)
  install(TARGETS knee_tune RUNTIME COMPONENT runtime)
endif()
if(TARGET knee_sweep)
  install(TARGETS knee_sweep RUNTIME COMPONENT runtime)
endif()
if(TARGET knee_fit)  # built only with Ceres (apps/CMakeLists.txt)
  install(TARGETS knee_fit RUNTIME COMPONENT runtime)
endif()
if(TARGET knee_rt)  # the real-time loop and the ScienceMode4 stimulator (issue 22)
  install(TARGETS knee_rt RUNTIME COMPONENT runtime)
endif()

# ---- Debian package: cpack -G DEB -----------------------------------------------------
# One package with everything installed above, under /usr. Depends from
# dpkg-shlibdeps (knee_sim's yaml-cpp and SUNDIALS, libstdc++ of the C
# library); Eigen only for the C++ core, hence a recommendation.
set(KNEECTL_DEB_MAINTAINER "kneectl maintainers <maintainers@users.noreply.kneectl.example>"
  CACHE STRING "Maintainer field of the Debian package")
set(CPACK_PACKAGE_NAME kneectl)
set(CPACK_PACKAGE_VENDOR "kneectl")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION "Controller of Ghajari et al. 2022 for knee hybrid neuroprostheses: \
FES of the quadriceps and an electric motor share the work of holding the knee on a target, and a \
persistent-dwell-time scheduler hands the load to the motor when the muscle tires. Contains the \
header-only C++20 core (kneectl::core, needs Eigen), the C API kneectl.h as static and shared \
library (kneectl::c, kneectl::c_shared, pkg-config kneectl), and the knee_sim scenario runner with \
its configurations in /usr/share/kneectl/config.")
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${KNEECTL_DEB_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libeigen3-dev (>= 3.3), pkg-config")
set(CPACK_STRIP_FILES OFF)
include(CPack)
