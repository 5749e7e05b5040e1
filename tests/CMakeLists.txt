find_package(GTest REQUIRED)
include(GoogleTest)

# One gtest executable per area; gtest_discover_tests makes each TEST a ctest test.
function(kneectl_add_gtest name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE kneectl::core kneectl_warnings GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(core)
add_subdirectory(realtime)

# The installed package: cmake --install into a scratch prefix, then separate
# projects build and run against it (tests/package_test.cmake). Consumers get
# the main build's compilers but none of its flags; an ASan/UBSan-built
# libkneectl cannot be linked by an unsanitized C program, so the C consumers
# are left out of sanitizer builds (the header-only C++ consumer is not).
set(kneectl_package_dir ${CMAKE_CURRENT_BINARY_DIR}/package_test)
set(kneectl_consumer_args -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DPREFIX=${kneectl_package_dir}/install/prefix
    -DC_COMPILER=${CMAKE_C_COMPILER} -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -DGENERATOR=${CMAKE_GENERATOR})
add_test(NAME package_install
  COMMAND ${CMAKE_COMMAND} -DMODE=install -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DWORK_DIR=${kneectl_package_dir}/install -P ${CMAKE_CURRENT_SOURCE_DIR}/package_test.cmake)
set_tests_properties(package_install PROPERTIES FIXTURES_SETUP kneectl_installed RESOURCE_LOCK kneectl_install_tree)
add_test(NAME package_find_package_consumer
  COMMAND ${CMAKE_COMMAND} -DMODE=cxx ${kneectl_consumer_args}
          -DWORK_DIR=${kneectl_package_dir}/cxx -P ${CMAKE_CURRENT_SOURCE_DIR}/package_test.cmake)
set(kneectl_consumer_tests package_find_package_consumer)
if(CMAKE_C_FLAGS MATCHES "-fsanitize" OR CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  message(STATUS "kneectl: C package consumers left out of this sanitizer build")
else()
  add_test(NAME package_find_package_c_consumer
    COMMAND ${CMAKE_COMMAND} -DMODE=c ${kneectl_consumer_args}
            -DWORK_DIR=${kneectl_package_dir}/c -P ${CMAKE_CURRENT_SOURCE_DIR}/package_test.cmake)
  list(APPEND kneectl_consumer_tests package_find_package_c_consumer)
  find_program(KNEECTL_PKG_CONFIG NAMES pkg-config pkgconf)
  if(KNEECTL_PKG_CONFIG)
    add_test(NAME package_pkg_config_c_consumer
      COMMAND ${CMAKE_COMMAND} -DMODE=pkg-config ${kneectl_consumer_args} -DPKG_CONFIG=${KNEECTL_PKG_CONFIG}
              -DWORK_DIR=${kneectl_package_dir}/pkg-config -P ${CMAKE_CURRENT_SOURCE_DIR}/package_test.cmake)
    list(APPEND kneectl_consumer_tests package_pkg_config_c_consumer)
  else()
    message(STATUS "kneectl: pkg-config not found; package_pkg_config_c_consumer left out")
  endif()
endif()
set_tests_properties(${kneectl_consumer_tests} PROPERTIES FIXTURES_REQUIRED kneectl_installed)
set_tests_properties(package_install ${kneectl_consumer_tests} PROPERTIES LABELS package)

# The Debian package (cpack -G DEB), checked without installing it.
find_program(KNEECTL_DPKG_DEB dpkg-deb)
find_program(KNEECTL_DPKG_SHLIBDEPS dpkg-shlibdeps)
find_program(KNEECTL_FILE file)
if(NOT TARGET knee_sim OR NOT KNEECTL_DPKG_DEB OR NOT KNEECTL_DPKG_SHLIBDEPS OR NOT KNEECTL_FILE)
  message(STATUS "kneectl: package_deb left out (needs knee_sim, dpkg-deb, dpkg-shlibdeps and file)")
else()
  add_test(NAME package_deb
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${kneectl_package_dir}/deb
            -DCPACK=${CMAKE_CPACK_COMMAND} -DDPKG_DEB=${KNEECTL_DPKG_DEB} -DKNEE_SIM=$<TARGET_FILE:knee_sim>
            -P ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.cmake)
  set_tests_properties(package_deb PROPERTIES LABELS package RESOURCE_LOCK kneectl_install_tree TIMEOUT 300)
endif()

# knee_sim's libraries (yaml-cpp, SUNDIALS) come with the apps.
if(KNEECTL_BUILD_APPS)
  add_subdirectory(cvode)
  add_subdirectory(cli)
  find_package(Threads REQUIRED)
  add_subdirectory(device)
  add_subdirectory(slurm)
endif()
add_subdirectory(capi)
add_subdirectory(firmware)
add_subdirectory(peer)
add_subdirectory(regression)
add_subdirectory(docs)

# The Python module under /usr/bin/python3 (label python).
if(TARGET kneectl_python)
  add_subdirectory(python)
endif()
