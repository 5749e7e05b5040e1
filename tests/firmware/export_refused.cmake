# knee_sim --export-params on a config the parameter block cannot carry (a PID
# option C API v1 lacks): exit 3, one stderr line naming the key, no file.
#   cmake -DKNEE_SIM=… -DCONFIG=… -DOUT=… -P export_refused.cmake
file(REMOVE "${OUT}" "${OUT}.tmp")
execute_process(COMMAND "${KNEE_SIM}" --config "${CONFIG}" --set controller.motor_pid.anti_windup=back_calculation
                        --export-params "${OUT}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("exit ${rc}; stderr: ${err}")
string(REGEX MATCHALL "\n" newlines "${err}")
list(LENGTH newlines lines)
if(NOT rc EQUAL 3 OR NOT lines EQUAL 1 OR NOT err MATCHES "controller.motor_pid.anti_windup" OR NOT out STREQUAL ""
   OR EXISTS "${OUT}" OR EXISTS "${OUT}.tmp")
  message(FATAL_ERROR "expected exit 3, one error line naming controller.motor_pid.anti_windup, no output, no file")
endif()
