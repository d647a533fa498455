# A one-node Slurm cluster started and stopped by the test itself
# (slurm_test.sh; docs/distributed.md, "Tested"). Skipped (exit 77) when not
# root or when munge/Slurm are not installed.
add_test(NAME Slurm.ArrayJobWithARequeuedShardMergesToOneRun
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:foresight>
                 ${CMAKE_CURRENT_SOURCE_DIR}/experiment.json)
set_tests_properties(Slurm.ArrayJobWithARequeuedShardMergesToOneRun PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 1200)
