# C API (issue 6): a C11 program drives the controller through kneectl.h and
# must reproduce the C++ ClosedLoop<float> run bit for bit, linked with the
# static (kneectl::c) and the shared (kneectl::c_shared) library.
add_library(capi_plant_helper STATIC capi_plant_helper.cpp)
target_link_libraries(capi_plant_helper PRIVATE kneectl::core kneectl_warnings)
target_include_directories(capi_plant_helper PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

foreach(_kneectl_lib IN ITEMS kneectl_c kneectl_c_shared)
  string(REPLACE kneectl_c capi_paper_test _kneectl_test ${_kneectl_lib})
  add_executable(${_kneectl_test} capi_paper_test.c)
  set_target_properties(${_kneectl_test} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(${_kneectl_test} PRIVATE -Wall -Wextra -Wpedantic)
  target_link_libraries(${_kneectl_test} PRIVATE ${_kneectl_lib} capi_plant_helper m)
  add_test(NAME ${_kneectl_test} COMMAND ${_kneectl_test})
  set_tests_properties(${_kneectl_test} PROPERTIES LABELS capi)
endforeach()

# C API v1 (issue 10 item 6): version, struct_size, layout, every field
# validated with its C path, faults and clears, the fatigue estimate.
add_executable(capi_v1_test capi_v1_test.c)
set_target_properties(capi_v1_test PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(capi_v1_test PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(capi_v1_test PRIVATE kneectl_c m)
add_test(NAME capi_v1_test COMMAND capi_v1_test)
set_tests_properties(capi_v1_test PROPERTIES LABELS capi)

# kneectl_options (issue 12 in C): PID options, blend + feed-forward,
# hysteresis, the model and the estimator, each bit for bit the C++ run.
kneectl_add_gtest(capi_options_test capi_options_test.cpp)
target_link_libraries(capi_options_test PRIVATE kneectl_c)

# Issue 20: the C API under hostile sample streams, resets, re-inits and
# failed calls, with random caps and gains; and each review finding alone.
kneectl_add_gtest(capi_adversarial_test capi_adversarial_test.cpp)
target_link_libraries(capi_adversarial_test PRIVATE kneectl_c)
# The property draws use the tools' one generator (src/sim/seeded_rng.hpp, header-only).
target_include_directories(capi_adversarial_test PRIVATE ${PROJECT_SOURCE_DIR}/src)

# Issue 19: a caller may not size the controller storage differently from the
# library it links. kneectl.h stops a C build that sets
# KNEECTL_CONTROLLER_STORAGE_BYTES without KNEECTL_STORAGE_BUILT_FROM_SOURCE
# (the test passes on that #error's text); with both it compiles (firmware/).
if(CMAKE_C_COMPILER_LOADED)
  add_test(NAME capi_storage_size_override_refused
    COMMAND ${CMAKE_C_COMPILER} -std=c11 -fsyntax-only -DKNEECTL_CONTROLLER_STORAGE_BYTES=768
            -I${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/capi_v1_test.c)
  set_tests_properties(capi_storage_size_override_refused PROPERTIES LABELS capi
    PASS_REGULAR_EXPRESSION "KNEECTL_CONTROLLER_STORAGE_BYTES differs from the installed library")
  add_test(NAME capi_storage_size_override_from_source_compiles
    COMMAND ${CMAKE_C_COMPILER} -std=c11 -fsyntax-only -DKNEECTL_CONTROLLER_STORAGE_BYTES=768
            -DKNEECTL_STORAGE_BUILT_FROM_SOURCE -I${PROJECT_SOURCE_DIR}/include
            ${CMAKE_CURRENT_SOURCE_DIR}/capi_v1_test.c)
  set_tests_properties(capi_storage_size_override_from_source_compiles PROPERTIES LABELS capi)
endif()

# Issue 19: the C structs' layout, generated from the field lists, held to
# tests/data/capi_abi_layout.txt (regenerate with `capi_abi_layout --print`
# only for an intended ABI change).
add_executable(capi_abi_layout capi_abi_layout.cpp)
target_link_libraries(capi_abi_layout PRIVATE kneectl::core kneectl_warnings)
add_test(NAME capi_abi_layout COMMAND capi_abi_layout ${PROJECT_SOURCE_DIR}/tests/data/capi_abi_layout.txt)
set_tests_properties(capi_abi_layout PROPERTIES LABELS capi)
