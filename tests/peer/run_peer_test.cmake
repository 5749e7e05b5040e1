# Runs knee_sim and the Python peer on the same config, then compares them.
file(MAKE_DIRECTORY ${WORK_DIR})
set(ks_csv ${WORK_DIR}/knee_sim_paper.csv)
set(peer_csv ${WORK_DIR}/peer_paper.csv)
execute_process(COMMAND ${KNEE_SIM} --config ${CONFIG}
  OUTPUT_FILE ${ks_csv} ERROR_VARIABLE ks_err RESULT_VARIABLE ks_rc)
if(NOT ks_rc EQUAL 0)
  message(FATAL_ERROR "knee_sim failed (${ks_rc}): ${ks_err}")
endif()
execute_process(COMMAND ${PYTHON} ${PEER} --config ${CONFIG} --out ${peer_csv}
  ERROR_VARIABLE peer_err RESULT_VARIABLE peer_rc)
if(NOT peer_rc EQUAL 0)
  message(FATAL_ERROR "peer_knee_sim.py failed (${peer_rc}): ${peer_err}")
endif()
execute_process(COMMAND ${PYTHON} ${COMPARE} ${ks_csv} ${peer_csv}
  OUTPUT_VARIABLE cmp_out ERROR_VARIABLE cmp_err RESULT_VARIABLE cmp_rc)
message(STATUS "${cmp_out}${cmp_err}")
if(NOT cmp_rc EQUAL 0)
  message(FATAL_ERROR "the peer disagrees with knee_sim")
endif()
