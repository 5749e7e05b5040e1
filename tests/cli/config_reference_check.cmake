# docs/config.md must be exactly what `knee_sim --print-config-reference`
# prints (the key reference generated from the loader's schema table).
# -DKNEE_SIM=<knee_sim> -DDOC=<docs/config.md> -DWORK_DIR=<scratch dir>
file(MAKE_DIRECTORY "${WORK_DIR}")
set(_generated "${WORK_DIR}/config.md")
execute_process(COMMAND "${KNEE_SIM}" --print-config-reference
  OUTPUT_FILE "${_generated}" RESULT_VARIABLE _rc ERROR_VARIABLE _err)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "knee_sim --print-config-reference exited ${_rc}: ${_err}")
endif()
file(READ "${_generated}" _new)
file(READ "${DOC}" _old)
if(NOT _new STREQUAL _old)
  message(FATAL_ERROR "docs/config.md is stale (the schema table in src/config/config_loader.cpp changed). "
                      "Regenerate it from the source tree with:\n"
                      "  build/default/apps/knee_sim --print-config-reference > docs/config.md\n"
                      "(generated text for comparison: ${_generated})")
endif()
