# knee_rt on bad command lines and configs: the documented exit code, exactly
# one stderr line, nothing on stdout, no stats file.
#   cmake -DKNEE_RT=… -DCONFIG=… -DWORK_DIR=… -P knee_rt_bad_input.cmake
file(MAKE_DIRECTORY "${WORK_DIR}")
set(json "${WORK_DIR}/stats.json")
# code|arguments separated by commas
set(cases
  "2|--config,${CONFIG}"
  "2|--config,${CONFIG},--duration-s,zero"
  "2|--config,${CONFIG},--duration-s,0"
  "2|--config,${CONFIG},--duration-s,1,--no-such-option"
  "2|--config,${CONFIG},--duration-s,1,--stats-json,${WORK_DIR}/no/such/dir/s.json"
  "3|--config,${WORK_DIR}/missing.yaml,--duration-s,1,--stats-json,${json}"
  "3|--config,${CONFIG},--duration-s,0.005,--stats-json,${json}")
foreach(c IN LISTS cases)
  string(REPLACE "|" ";" parts "${c}")
  string(REPLACE "," ";" parts "${parts}")
  list(GET parts 0 expected)
  list(REMOVE_AT parts 0)
  file(REMOVE "${json}")
  execute_process(COMMAND "${KNEE_RT}" ${parts} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  string(REGEX MATCHALL "\n" newlines "${err}")
  list(LENGTH newlines lines)
  message("knee_rt ${parts}: exit ${rc}: ${err}")
  if(NOT rc EQUAL expected OR NOT lines EQUAL 1 OR NOT out STREQUAL "" OR EXISTS "${json}")
    message(FATAL_ERROR "expected exit ${expected}, one stderr line, empty stdout, no stats file")
  endif()
endforeach()
