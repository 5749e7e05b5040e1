# scripts/slurm_sweep.sh under a real Slurm (issue 23): a one-node cluster on
# localhost from Debian's slurm-wlm and munge, a 4-task sbatch --array, the
# merge byte-identical to the unsharded run. It needs root (CI runs as root)
# and fails, saying why, as another user or without the daemons installed.
add_test(NAME slurm_array_job
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_array_test.sh $<TARGET_FILE:knee_sweep> ${PROJECT_SOURCE_DIR}
    ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(slurm_array_job PROPERTIES LABELS slurm TIMEOUT 400)
