# The Python peer (scripts/peer_knee_sim.py, issue 7) against knee_sim on the
# full paper scenario: same mode changes (each within one tick), same modes
# elsewhere, θ within 1e-6 rad (tests/peer/compare_modes.py says why).
# Needs knee_sim and Debian's /usr/bin/python3 with numpy, scipy and yaml
# (the first python3 on PATH may lack them); skipped with a message otherwise.
# The peer takes a few seconds for the 100 s scenario.
find_program(KNEECTL_PEER_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(KNEECTL_PEER_PYTHON)
  execute_process(COMMAND ${KNEECTL_PEER_PYTHON} -c "import numpy, scipy.integrate, yaml"
    RESULT_VARIABLE _kneectl_peer_imports OUTPUT_QUIET ERROR_QUIET)
endif()
if(NOT TARGET knee_sim)
  message(STATUS "tests/peer: skipped (no knee_sim target)")
elseif(NOT KNEECTL_PEER_PYTHON OR NOT _kneectl_peer_imports EQUAL 0)
  message(STATUS "tests/peer: skipped (/usr/bin/python3 with numpy, scipy, yaml not found)")
else()
  add_test(NAME peer_mode_sequence_matches_knee_sim
    COMMAND ${CMAKE_COMMAND}
      -DKNEE_SIM=$<TARGET_FILE:knee_sim>
      -DPYTHON=${KNEECTL_PEER_PYTHON}
      -DPEER=${PROJECT_SOURCE_DIR}/scripts/peer_knee_sim.py
      -DCOMPARE=${CMAKE_CURRENT_SOURCE_DIR}/compare_modes.py
      -DCONFIG=${PROJECT_SOURCE_DIR}/config/paper.yaml
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_peer_test.cmake)
  set_tests_properties(peer_mode_sequence_matches_knee_sim PROPERTIES TIMEOUT 300)
endif()
