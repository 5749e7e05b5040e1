# knee_sim with the CVODE integrator, end to end (cmake -P script).
#   -DKNEE_SIM=<exe> -DCONFIG=<paper.yaml> -DWORK_DIR=<dir> -DCASE=<name> [-DLAUNCHER=<valgrind;args>]
# CASE too_much_accuracy | max_steps : a forced CVODE failure must exit 4 with
#   one stderr line naming the CVODE flag and the time, and CSV rows only up to
#   the failed tick.
# CASE statistics : a short successful run reports CVODE's statistics on
#   stderr and in --summary-json.
cmake_minimum_required(VERSION 3.25)
include(${CMAKE_CURRENT_LIST_DIR}/../ctest_script_support.cmake)
file(MAKE_DIRECTORY "${WORK_DIR}")
set(json "${WORK_DIR}/${CASE}.json")
file(REMOVE "${json}")

if(CASE STREQUAL "too_much_accuracy")
  set(args --set simulation.cvode.rtol=1e-30 --set simulation.cvode.atol=1e-30)
  set(expect_exit 4)
  set(expect_flag "CV_TOO_MUCH_ACC")
elseif(CASE STREQUAL "max_steps")
  set(args --set simulation.cvode.max_steps=1)
  set(expect_exit 4)
  set(expect_flag "CV_TOO_MUCH_WORK")
elseif(CASE STREQUAL "statistics")
  set(args --set simulation.duration_s=2)
  set(expect_exit 0)
else()
  message(FATAL_ERROR "unknown CASE '${CASE}'")
endif()

execute_process(
  COMMAND ${LAUNCHER} "${KNEE_SIM}" --config "${CONFIG}" --integrator cvode ${args} --summary-json "${json}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)

if(NOT rc STREQUAL "${expect_exit}")
  message(FATAL_ERROR "exit ${rc}, expected ${expect_exit}; stderr:\n${err}")
endif()
string(REGEX MATCHALL "\n" out_newlines "${out}")
list(LENGTH out_newlines out_lines)

if(expect_exit EQUAL 4)
  if(LAUNCHER)
    # valgrind writes its own report to stderr; keep knee_sim's lines only.
    string(REGEX REPLACE "==[0-9]+==[^\n]*\n" "" err "${err}")
  endif()
  string(REGEX MATCHALL "\n" err_newlines "${err}")
  list(LENGTH err_newlines err_lines)
  if(NOT err_lines EQUAL 1)
    message(FATAL_ERROR "expected exactly one stderr line, got ${err_lines}:\n${err}")
  endif()
  expect_texts(stderr "${err}" "knee_sim: " "${expect_flag}" "at t = " "could not reach tick 1")
  # Header + the row of tick 0; the plant never reached tick 1.
  if(NOT out_lines EQUAL 2)
    message(FATAL_ERROR "expected the header and one CSV row, got ${out_lines} lines")
  endif()
  file(READ "${json}" summary)
  string(FIND "${summary}" "\"status\": \"integrator_failed\"" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "summary JSON lacks the failed status:\n${summary}")
  endif()
else()
  # 2 s at 100 Hz: ticks 0..200, 200 integrated intervals, one re-init each.
  if(NOT out_lines EQUAL 202)
    message(FATAL_ERROR "expected 202 CSV lines, got ${out_lines}")
  endif()
  expect_texts("stderr summary" "${err}" "cvode (rtol 1e-10, atol 1e-12)" "cvode: " " steps, "
               " Jacobian evaluations, " " error-test failures, " "200 re-inits")
  file(READ "${json}" summary)
  foreach(key steps rhs_evals jac_evals linear_setups error_test_failures nonlinear_iterations reinits)
    string(JSON value ERROR_VARIABLE json_error GET "${summary}" cvode ${key})
    if(json_error)
      message(FATAL_ERROR "summary JSON: cvode.${key}: ${json_error}\n${summary}")
    endif()
    if(NOT value MATCHES "^[0-9]+$")
      message(FATAL_ERROR "summary JSON: cvode.${key} = '${value}', expected a count")
    endif()
  endforeach()
  string(JSON reinits GET "${summary}" cvode reinits)
  string(JSON steps GET "${summary}" cvode steps)
  if(NOT reinits EQUAL 200 OR steps LESS 200)
    message(FATAL_ERROR "summary JSON: reinits ${reinits} (expected 200), steps ${steps} (expected >= 200)")
  endif()
endif()
