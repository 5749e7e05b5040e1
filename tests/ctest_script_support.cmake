# What the ctest `cmake -P` drivers share (include it with
# include(${CMAKE_CURRENT_LIST_DIR}/.../ctest_script_support.cmake)).

# run(COMMAND...): runs it and fails the test with its output unless it exits
# 0; its standard output is left in run_output.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

# expect_texts(WHAT TEXT NEEDLE...): each needle must appear in TEXT; WHAT
# names TEXT in the failure ("stderr", "the summary").
function(expect_texts what text)
  foreach(needle IN LISTS ARGN)
    string(FIND "${text}" "${needle}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "${what} lacks '${needle}':\n${text}")
    endif()
  endforeach()
endfunction()
