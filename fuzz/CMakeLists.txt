# Fuzzing (issue 11). One source per target; each defines
# LLVMFuzzerTestOneInput and is built twice:
#  - <target>_replay, always with the tests: the target plus replay_main.cpp
#    under the normal compiler, run by ctest (label fuzz) over the checked-in
#    corpus in corpus/<target>/, so CI replays every seed and past finding;
#  - <target>, with KNEECTL_BUILD_FUZZERS=ON and clang: the libFuzzer binary
#    (-fsanitize=fuzzer,address,undefined) that scripts/fuzz.sh runs.
if(NOT TARGET kneectl_sim OR NOT TARGET kneectl_c OR NOT TARGET kneectl_sweep)
  message(STATUS "kneectl: fuzz targets disabled (they need KNEECTL_BUILD_APPS)")
  return()
endif()

set(KNEECTL_FUZZ_TARGETS fuzz_config_text fuzz_config_overrides fuzz_capi fuzz_sweep_file fuzz_sm4_reply)

# The shipped configs, embedded for the override target.
foreach(_cfg IN ITEMS paper fes_only sine_tracking)
  string(TOUPPER ${_cfg} _upper)
  file(READ ${PROJECT_SOURCE_DIR}/config/${_cfg}.yaml KNEECTL_FUZZ_${_upper}_YAML)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/${_cfg}.yaml)
endforeach()
configure_file(embedded_configs.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_configs.hpp @ONLY)

function(kneectl_fuzz_link target source)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
  target_compile_definitions(${target} PRIVATE KNEECTL_FUZZ_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  if(source MATCHES "^fuzz_capi")
    target_link_libraries(${target} PRIVATE kneectl::c kneectl::core kneectl_warnings)  # kneectl_fields.hpp
  elseif(source MATCHES "^fuzz_sweep")
    target_link_libraries(${target} PRIVATE kneectl::sweep kneectl_warnings)
  elseif(source MATCHES "^fuzz_sm4")
    target_link_libraries(${target} PRIVATE kneectl::device kneectl_warnings)
  else()
    target_link_libraries(${target} PRIVATE kneectl::sim kneectl_warnings)
  endif()
endfunction()

if(KNEECTL_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "KNEECTL_BUILD_FUZZERS needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang, or use scripts/fuzz.sh")
  endif()
  set(_kneectl_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  # The code under test gets coverage instrumentation too (yaml-cpp, a system
  # library, does not: libFuzzer sees its effects only through the loader).
  foreach(_lib IN ITEMS kneectl_sim kneectl_c kneectl_sweep kneectl_device)
    target_compile_options(${_lib} PRIVATE -fsanitize=fuzzer-no-link ${_kneectl_sanitizers})
  endforeach()
  foreach(_t IN LISTS KNEECTL_FUZZ_TARGETS)
    add_executable(${_t} ${_t}.cpp)
    kneectl_fuzz_link(${_t} ${_t})
    target_compile_options(${_t} PRIVATE -fsanitize=fuzzer ${_kneectl_sanitizers})
    target_link_options(${_t} PRIVATE -fsanitize=fuzzer ${_kneectl_sanitizers})
  endforeach()
endif()

if(KNEECTL_BUILD_TESTS)
  add_library(kneectl_fuzz_replay_main OBJECT replay_main.cpp)
  target_link_libraries(kneectl_fuzz_replay_main PRIVATE kneectl_warnings)
  foreach(_t IN LISTS KNEECTL_FUZZ_TARGETS)
    add_executable(${_t}_replay ${_t}.cpp $<TARGET_OBJECTS:kneectl_fuzz_replay_main>)
    kneectl_fuzz_link(${_t}_replay ${_t})
    if(KNEECTL_BUILD_FUZZERS)  # the libraries carry sanitizer calls then
      target_link_options(${_t}_replay PRIVATE -fsanitize=fuzzer-no-link ${_kneectl_sanitizers})
    endif()
    add_test(NAME fuzz_replay_${_t}
             COMMAND ${_t}_replay --timeout=10 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${_t})
    set_tests_properties(fuzz_replay_${_t} PROPERTIES LABELS fuzz TIMEOUT 600)
  endforeach()
endif()
