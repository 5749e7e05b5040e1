# knee_sim end to end (the real binary on real files) and the kneectl_sim
# library (loader, CSV row, metrics) directly.
kneectl_add_gtest(knee_sim_cli_tests knee_sim_cli_test.cpp process.cpp)
add_dependencies(knee_sim_cli_tests knee_sim)
target_compile_definitions(knee_sim_cli_tests PRIVATE
  KNEE_SIM_PATH="$<TARGET_FILE:knee_sim>"
  KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CLI_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  CLI_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
if(TARGET kneectl_cvode)
  target_compile_definitions(knee_sim_cli_tests PRIVATE KNEECTL_HAVE_CVODE=1)
endif()

kneectl_add_gtest(sim_library_tests config_loader_test.cpp run_metrics_test.cpp safety_property_test.cpp
  stimulator_takeover_test.cpp)
target_link_libraries(sim_library_tests PRIVATE kneectl::sim)
target_compile_definitions(sim_library_tests PRIVATE KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  KNEECTL_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")

# docs/config.md is generated from the schema table; fails when it is stale.
add_test(NAME config_reference_doc_up_to_date
  COMMAND ${CMAKE_COMMAND}
    -DKNEE_SIM=$<TARGET_FILE:knee_sim>
    -DDOC=${PROJECT_SOURCE_DIR}/docs/config.md
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/config_reference
    -P ${CMAKE_CURRENT_SOURCE_DIR}/config_reference_check.cmake)

# knee_tune end to end and the tuning library (only where NLopt built knee_tune).
if(TARGET knee_tune)
  find_package(yaml-cpp 0.7 REQUIRED)  # the test reads knee_tune's YAML back
  kneectl_add_gtest(knee_tune_cli_tests knee_tune_cli_test.cpp process.cpp)
  add_dependencies(knee_tune_cli_tests knee_tune knee_sim)
  target_link_libraries(knee_tune_cli_tests PRIVATE kneectl_tuning yaml-cpp)
  target_compile_definitions(knee_tune_cli_tests PRIVATE
    KNEE_TUNE_PATH="$<TARGET_FILE:knee_tune>"
    KNEE_SIM_PATH="$<TARGET_FILE:knee_sim>"
    KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CLI_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
endif()

# knee_sweep end to end and the sweep library's draws (docs/sweep.md).
kneectl_add_gtest(knee_sweep_cli_tests knee_sweep_cli_test.cpp process.cpp)
add_dependencies(knee_sweep_cli_tests knee_sweep knee_sim)
target_link_libraries(knee_sweep_cli_tests PRIVATE kneectl::sweep)
target_compile_definitions(knee_sweep_cli_tests PRIVATE
  KNEE_SWEEP_PATH="$<TARGET_FILE:knee_sweep>"
  KNEE_SIM_PATH="$<TARGET_FILE:knee_sim>"
  KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CLI_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work_sweep")
# The batched simulator and rk4-adaptive (issue 23): lane independence, row
# identity, and every scenario within 1e-6 rad of CVODE.
kneectl_add_gtest(batch_sim_tests batch_sim_test.cpp)
target_link_libraries(batch_sim_tests PRIVATE kneectl::sweep)
target_compile_definitions(batch_sim_tests PRIVATE KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# No inline function compiled with AVX2 may be chosen by the linker for
# SSE2-only callers: the AVX2 kernel's object exports only avx2 instantiations.
find_program(KNEECTL_NM NAMES nm)
get_property(_kneectl_avx2_kernel GLOBAL PROPERTY KNEECTL_AVX2_KERNEL)
if(KNEECTL_NM AND _kneectl_avx2_kernel)
  add_test(NAME batch_avx2_symbols
    COMMAND ${CMAKE_COMMAND} -DNM=${KNEECTL_NM} "-DOBJECTS=$<TARGET_OBJECTS:kneectl_sim>"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/batch_avx2_symbols.cmake)
endif()

add_test(NAME slurm_sweep_merge
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_sweep_test.sh $<TARGET_FILE:knee_sweep> ${PROJECT_SOURCE_DIR}
    ${CMAKE_CURRENT_BINARY_DIR}/slurm_sweep)

# knee_rt (issue 14): 5 s in real time, CSV identical to knee_sim's, the
# timing figures present (not judged); --realtime says what it was granted;
# bad command lines give one error line and no CSV.
if(TARGET knee_rt)
  add_test(NAME knee_rt_5s_matches_knee_sim
    COMMAND ${CMAKE_COMMAND} -DKNEE_RT=$<TARGET_FILE:knee_rt> -DKNEE_SIM=$<TARGET_FILE:knee_sim>
            -DCONFIG=${PROJECT_SOURCE_DIR}/config/paper.yaml -DDURATION=5 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/knee_rt
            -P ${CMAKE_CURRENT_SOURCE_DIR}/knee_rt_check.cmake)
  add_test(NAME knee_rt_realtime_request
    COMMAND ${CMAKE_COMMAND} -DKNEE_RT=$<TARGET_FILE:knee_rt> -DKNEE_SIM=$<TARGET_FILE:knee_sim>
            -DCONFIG=${PROJECT_SOURCE_DIR}/config/paper.yaml -DDURATION=0.5 -DREALTIME=ON
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/knee_rt_realtime -P ${CMAKE_CURRENT_SOURCE_DIR}/knee_rt_check.cmake)
  add_test(NAME knee_rt_realtime_not_permitted
    COMMAND ${CMAKE_COMMAND} -DKNEE_RT=$<TARGET_FILE:knee_rt> -DKNEE_SIM=$<TARGET_FILE:knee_sim>
            -DCONFIG=${PROJECT_SOURCE_DIR}/config/paper.yaml -DDURATION=0.5 -DREALTIME=DENIED
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/knee_rt_denied -P ${CMAKE_CURRENT_SOURCE_DIR}/knee_rt_check.cmake)
  add_test(NAME knee_rt_bad_input
    COMMAND ${CMAKE_COMMAND} -DKNEE_RT=$<TARGET_FILE:knee_rt> -DCONFIG=${PROJECT_SOURCE_DIR}/config/paper.yaml
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/knee_rt_bad -P ${CMAKE_CURRENT_SOURCE_DIR}/knee_rt_bad_input.cmake)
  set_tests_properties(knee_rt_5s_matches_knee_sim knee_rt_realtime_request knee_rt_realtime_not_permitted
    knee_rt_bad_input
    PROPERTIES LABELS knee_rt TIMEOUT 60)
endif()

# Issue 21: the open-loop scheduler, the current driving the patient, and
# knee_fit end to end (where Ceres built it).
if(TARGET knee_fit)
  kneectl_add_gtest(knee_fit_tests knee_fit_test.cpp process.cpp)
  add_dependencies(knee_fit_tests knee_fit)
  target_link_libraries(knee_fit_tests PRIVATE kneectl_fit)
  target_compile_definitions(knee_fit_tests PRIVATE
    KNEE_FIT_PATH="$<TARGET_FILE:knee_fit>"
    KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CLI_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work_fit")
endif()
