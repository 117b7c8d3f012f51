# proprio::sweep: the hashes and the spec (unit tests) and `proprio sweep` end to end (local
# backend: rows equal single runs, reruns, resume, a failed run, spec errors, the slurm dry run).
proprio_test(NAME test_study SOURCES test_study.cpp DEPS proprio::sweep proprio_test_helpers nlohmann_json::nlohmann_json TIMEOUT 300)
add_dependencies(test_study proprio)
target_compile_definitions(test_study PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")

# The slurm backend against a real single-node Slurm started by the test (munged, slurmctld,
# slurmd in a temporary folder); skipped where the packages are absent or not root.
proprio_test(NAME test_study_slurm SOURCES test_study_slurm.cpp DEPS proprio::sweep proprio_test_helpers TIMEOUT 300)
add_dependencies(test_study_slurm proprio)
target_compile_definitions(test_study_slurm PRIVATE PROPRIO_CLI="$<TARGET_FILE:proprio>")
