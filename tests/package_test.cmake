# ctest driver for the installed package. -DMODE=<mode> -DWORK_DIR=<scratch> and:
#   install    -DBUILD_DIR: cmake --install the build tree into WORK_DIR/prefix
#              (the consumer modes use that prefix: ctest fixture kneectl_installed)
#   cxx        -DSOURCE_DIR -DPREFIX -DC_COMPILER -DCXX_COMPILER -DGENERATOR: tests/consumer
#              (C++, kneectl::core) with find_package; its compile line must carry
#              kneectl::core's -ffp-contract=off
#   c          same inputs: tests/consumer_c (C only, no Eigen) with find_package,
#              kneectl::c and kneectl::c_shared
#   pkg-config -DSOURCE_DIR -DPREFIX -DC_COMPILER -DPKG_CONFIG: tests/consumer_c/main.c
#              with `pkg-config --cflags --libs kneectl` (shared) and
#              `-static ... pkg-config --static --cflags --libs kneectl` (static)
# Compiler flags of the main build (sanitizers) are deliberately not passed on:
# only the compilers are, so the clang workflow builds clang consumers.
cmake_minimum_required(VERSION 3.25)
include(${CMAKE_CURRENT_LIST_DIR}/ctest_script_support.cmake)
function(expect_ok program)
  run(${program})
  if(NOT run_output MATCHES "^ok")
    message(FATAL_ERROR "${program} printed: ${run_output}")
  endif()
endfunction()
function(configure_consumer source)
  file(REMOVE_RECURSE ${WORK_DIR})
  run(${CMAKE_COMMAND} -S ${source} -B ${WORK_DIR} -G ${GENERATOR}
      -DCMAKE_C_COMPILER=${C_COMPILER} -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
      -DCMAKE_PREFIX_PATH=${PREFIX} -DCMAKE_EXPORT_COMPILE_COMMANDS=ON)
  run(${CMAKE_COMMAND} --build ${WORK_DIR})
endfunction()

if(MODE STREQUAL "install")
  file(REMOVE_RECURSE ${WORK_DIR})
  run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
elseif(MODE STREQUAL "cxx")
  configure_consumer(${SOURCE_DIR}/tests/consumer)
  file(READ ${WORK_DIR}/compile_commands.json commands)
  if(NOT commands MATCHES "-ffp-contract=off")
    message(FATAL_ERROR "kneectl::core's -ffp-contract=off did not reach the consumer:\n${commands}")
  endif()
  expect_ok(${WORK_DIR}/consumer)
elseif(MODE STREQUAL "c")
  configure_consumer(${SOURCE_DIR}/tests/consumer_c)
  expect_ok(${WORK_DIR}/consumer_c_static)
  expect_ok(${WORK_DIR}/consumer_c_shared)
elseif(MODE STREQUAL "pkg-config")
  file(REMOVE_RECURSE ${WORK_DIR})
  file(MAKE_DIRECTORY ${WORK_DIR})
  file(GLOB pc_files ${PREFIX}/lib*/pkgconfig/kneectl.pc ${PREFIX}/lib*/*/pkgconfig/kneectl.pc)
  list(LENGTH pc_files n)
  if(NOT n EQUAL 1)
    message(FATAL_ERROR "expected one installed kneectl.pc under ${PREFIX}, found: ${pc_files}")
  endif()
  get_filename_component(pc_dir ${pc_files} DIRECTORY)
  set(ENV{PKG_CONFIG_PATH} ${pc_dir})
  function(pkg_flags out)
    run(${PKG_CONFIG} ${ARGN} kneectl)
    string(STRIP "${run_output}" flags)
    separate_arguments(flags UNIX_COMMAND "${flags}")
    set(${out} ${flags} PARENT_SCOPE)
  endfunction()
  pkg_flags(libdir --variable=libdir)
  pkg_flags(shared_flags --cflags --libs)
  pkg_flags(static_flags --static --cflags --libs)
  message(STATUS "pkg-config: ${shared_flags} | --static: ${static_flags}")
  set(main ${SOURCE_DIR}/tests/consumer_c/main.c)
  # Shared: libkneectl.so.<SOVERSION> found at run time through the rpath.
  run(${C_COMPILER} -std=c11 ${main} ${shared_flags} -Wl,-rpath,${libdir} -o ${WORK_DIR}/pc_shared)
  expect_ok(${WORK_DIR}/pc_shared)
  find_program(READELF readelf)
  if(READELF)
    run(${READELF} -d ${WORK_DIR}/pc_shared)
    if(NOT run_output MATCHES "NEEDED[^\n]*libkneectl[.]so[.]")
      message(FATAL_ERROR "pc_shared does not load libkneectl.so:\n${run_output}")
    endif()
  endif()
  # Static: a fully static program, so only libkneectl.a and Libs.private
  # (the C++ runtime) can satisfy it; a missing -lstdc++/-lm fails the link.
  run(${C_COMPILER} -static -std=c11 ${main} ${static_flags} -o ${WORK_DIR}/pc_static)
  expect_ok(${WORK_DIR}/pc_static)
else()
  message(FATAL_ERROR "package_test.cmake: unknown MODE '${MODE}'")
endif()
