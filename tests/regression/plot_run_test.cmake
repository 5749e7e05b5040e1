# Runs knee_sim (paper and fes_only), then scripts/plot_run.py for each figure
# and for the combined one, and checks every PNG exists, is non-empty and
# starts with the PNG signature.
foreach(_v KNEE_SIM PYTHON3 SOURCE_DIR WORK_DIR)
  if(NOT DEFINED ${_v})
    message(FATAL_ERROR "plot_run_test.cmake: -D${_v}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run_sim out_csv)
  execute_process(COMMAND ${KNEE_SIM} --config ${SOURCE_DIR}/config/paper.yaml ${ARGN}
    OUTPUT_FILE ${out_csv} ERROR_VARIABLE _err RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "knee_sim ${ARGN} failed (${_rc}): ${_err}")
  endif()
endfunction()
run_sim(${WORK_DIR}/paper.csv)
run_sim(${WORK_DIR}/fes_only.csv --set controller.scheduler.type=fes_only)

set(_pngs)
foreach(_fig 5 6 7 all)
  set(_png ${WORK_DIR}/fig_${_fig}.png)
  execute_process(COMMAND ${PYTHON3} ${SOURCE_DIR}/scripts/plot_run.py ${WORK_DIR}/paper.csv
      --fes-only ${WORK_DIR}/fes_only.csv --figure ${_fig} -o ${_png}
    RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_VARIABLE _err)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "plot_run.py --figure ${_fig} failed (${_rc}):\n${_out}\n${_err}")
  endif()
  list(APPEND _pngs ${_png})
endforeach()

foreach(_png IN LISTS _pngs)
  if(NOT EXISTS ${_png})
    message(FATAL_ERROR "${_png} was not written")
  endif()
  file(SIZE ${_png} _size)
  file(READ ${_png} _magic LIMIT 8 HEX)
  if(_size LESS 1000 OR NOT _magic STREQUAL "89504e470d0a1a0a")
    message(FATAL_ERROR "${_png}: ${_size} bytes, signature ${_magic}: not a PNG")
  endif()
  message(STATUS "${_png}: ${_size} bytes")
endforeach()
