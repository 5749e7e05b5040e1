# knee_sim --export-params on a config the parameter block cannot carry (a PID
# option, the estimator, a hysteresis recovery threshold other than the C
# API's default): exit 3, one stderr line naming the key, no file.
#   cmake -DKNEE_SIM=… -DCONFIG=… -DOUT=… -DSETS="key=value[|key=value]" -DKEY=… -P export_refused.cmake
set(set_args)
string(REPLACE "|" ";" sets "${SETS}")
foreach(s IN LISTS sets)
  list(APPEND set_args --set "${s}")
endforeach()
file(REMOVE "${OUT}" "${OUT}.tmp")
execute_process(COMMAND "${KNEE_SIM}" --config "${CONFIG}" ${set_args} --export-params "${OUT}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("exit ${rc}; stderr: ${err}")
string(REGEX MATCHALL "\n" newlines "${err}")
list(LENGTH newlines lines)
if(NOT rc EQUAL 3 OR NOT lines EQUAL 1 OR NOT err MATCHES "${KEY}" OR NOT out STREQUAL ""
   OR EXISTS "${OUT}" OR EXISTS "${OUT}.tmp")
  message(FATAL_ERROR "expected exit 3, one error line naming ${KEY}, no output, no file")
endif()
