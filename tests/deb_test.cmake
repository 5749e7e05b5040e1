# ctest driver: cpack -G DEB from the build tree, then check the .deb without
# installing it: its control fields, its file list (dpkg-deb -c), and the
# knee_sim extracted from it (dpkg-deb -x) running the extracted
# share/kneectl/config/paper.yaml, with the same CSV as the build tree's knee_sim.
# Inputs: -DBUILD_DIR -DWORK_DIR -DCPACK -DDPKG_DEB -DKNEE_SIM=<build tree knee_sim>
cmake_minimum_required(VERSION 3.25)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
include(${CMAKE_CURRENT_LIST_DIR}/ctest_script_support.cmake)

run(${CPACK} -G DEB --config ${BUILD_DIR}/CPackConfig.cmake -B ${WORK_DIR}/cpack)
file(GLOB debs ${WORK_DIR}/cpack/*.deb)
list(LENGTH debs n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "expected one .deb in ${WORK_DIR}/cpack, found: ${debs}")
endif()
message(STATUS "package: ${debs}")

run(${DPKG_DEB} --field ${debs} Package Version Maintainer Depends Description)
set(control "${run_output}")
message(STATUS "control:\n${control}")
foreach(re "Package: kneectl\n" "Maintainer: [^\n]+<[^\n]+@[^\n]+>" "Depends:[^\n]*libstdc\\+\\+6"
           "Depends:[^\n]*libyaml-cpp" "Depends:[^\n]*libsundials-cvode" "Depends:[^\n]*libnlopt" "Description: [^\n]+")
  if(NOT control MATCHES "${re}")
    message(FATAL_ERROR "control fields do not match '${re}'")
  endif()
endforeach()

run(${DPKG_DEB} -c ${debs})
set(listing "${run_output}")
foreach(path usr/bin/knee_sim usr/bin/knee_tune usr/bin/knee_fit usr/bin/knee_rt usr/share/kneectl/config/paper.yaml usr/share/kneectl/config/fes_only.yaml
             usr/share/kneectl/config/identification.yaml usr/share/kneectl/config/identification_protocol.csv
             usr/include/kneectl/kneectl.h usr/include/kneectl/core.hpp
             "usr/lib[^ \n]*/libkneectl\\.a" "usr/lib[^ \n]*/libkneectl\\.so\\.[0-9.]+"
             "usr/lib[^ \n]*/pkgconfig/kneectl\\.pc" "usr/lib[^ \n]*/cmake/kneectl/kneectlConfig\\.cmake")
  if(NOT listing MATCHES " \\./${path}( |\n|$)")
    message(FATAL_ERROR "${path} is not in the package:\n${listing}")
  endif()
endforeach()

run(${DPKG_DEB} -x ${debs} ${WORK_DIR}/root)
set(extracted_sim ${WORK_DIR}/root/usr/bin/knee_sim)
set(extracted_config ${WORK_DIR}/root/usr/share/kneectl/config/paper.yaml)
run(${extracted_sim} --config ${extracted_config})
set(from_deb "${run_output}")
run(${KNEE_SIM} --config ${extracted_config})
if(NOT from_deb STREQUAL run_output OR from_deb STREQUAL "")
  message(FATAL_ERROR "the packaged knee_sim's paper CSV differs from the build tree's (or is empty)")
endif()
string(LENGTH "${from_deb}" csv_bytes)
message(STATUS "packaged knee_sim on packaged paper.yaml: ${csv_bytes} bytes of CSV, same as the build tree's")
