# Paper reproduction (issue 5): spec §8 bands, the answer file and the plot
# script, all through the real knee_sim binary.
if(NOT TARGET knee_sim)
  message(STATUS "tests/regression: knee_sim is not built (KNEECTL_BUILD_APPS=OFF); regression tests left out")
  return()
endif()

add_library(kneectl_regression_support STATIC run_table.cpp run_table.hpp)
target_compile_definitions(kneectl_regression_support PRIVATE
  KNEECTL_KNEE_SIM="$<TARGET_FILE:knee_sim>"
  KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(kneectl_regression_support PRIVATE kneectl_warnings)
add_dependencies(kneectl_regression_support knee_sim)

kneectl_add_gtest(kneectl_paper_bands_test paper_bands_test.cpp)
kneectl_add_gtest(kneectl_paper_answer_test paper_answer_test.cpp)
foreach(_t IN ITEMS kneectl_paper_bands_test kneectl_paper_answer_test)
  target_link_libraries(${_t} PRIVATE kneectl_regression_support)
  target_compile_definitions(${_t} PRIVATE KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
if(TARGET kneectl_cvode)  # knee_sim was built with --integrator cvode
  target_compile_definitions(kneectl_paper_bands_test PRIVATE KNEECTL_TEST_CVODE=1)
endif()

# The plot script on fresh paper and fes_only CSVs. Debian's python3-matplotlib
# serves /usr/bin/python3, which need not be the first python3 on PATH.
set(KNEECTL_PYTHON3 /usr/bin/python3 CACHE FILEPATH "Python 3 with numpy and matplotlib, for the plot tests")
execute_process(COMMAND ${KNEECTL_PYTHON3} -c "import matplotlib, numpy"
  RESULT_VARIABLE _kneectl_mpl_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT _kneectl_mpl_rc EQUAL 0)
  # Not skipped: the test below will fail and say why.
  message(WARNING "${KNEECTL_PYTHON3} cannot import matplotlib/numpy (scripts/install_deps.sh installs them); "
                  "regression_plot_run will fail")
endif()
add_test(NAME regression_plot_run
  COMMAND ${CMAKE_COMMAND}
    -DKNEE_SIM=$<TARGET_FILE:knee_sim>
    -DPYTHON3=${KNEECTL_PYTHON3}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/plot_run
    -P ${CMAKE_CURRENT_SOURCE_DIR}/plot_run_test.cmake)

# docs/reproduction.md must be what scripts/make_reproduction.py generates
# from the current knee_sim (table only; figures are not compared).
add_test(NAME regression_reproduction_doc_up_to_date
  COMMAND ${KNEECTL_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/make_reproduction.py
    --knee-sim $<TARGET_FILE:knee_sim> --check)

# docs/strategies.md must be what scripts/make_strategies.py generates from
# the current knee_sim (the strategy comparison, issue 12 item 4; table only).
add_test(NAME regression_strategies_doc_up_to_date
  COMMAND ${KNEECTL_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/make_strategies.py
    --knee-sim $<TARGET_FILE:knee_sim> --check)

# An in-process regression test: the library and the source tree's configs.
function(kneectl_add_sim_gtest name source)
  kneectl_add_gtest(${name} ${source})
  target_link_libraries(${name} PRIVATE kneectl::sim)
  target_compile_definitions(${name} PRIVATE KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

# config/smooth_handover.yaml's figures (issue 12 item 2), in-process.
kneectl_add_sim_gtest(kneectl_smooth_handover_test smooth_handover_test.cpp)

# The fatigue estimator's targets (issue 15 item 4), in-process.
kneectl_add_sim_gtest(kneectl_fatigue_estimator_test fatigue_estimator_test.cpp)
# ... and under an unmodelled torque, with the disturbance state (issue 24).
kneectl_add_sim_gtest(kneectl_disturbance_estimator_test disturbance_estimator_test.cpp)

# The 60-minute session (issue 13): float and double controllers choose the same modes.
kneectl_add_sim_gtest(kneectl_session_test session_test.cpp)
