# The real binary, driven from a shell script: outputs read back, error paths.
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:opd>)
set_tests_properties(cli PROPERTIES ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
# Issue 32: meaningless runs, --resume and -n with a start, Ctrl-C at several
# points, report.json and a reused output directory, --help and opd fields.
add_test(NAME cli_runs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_runs.sh $<TARGET_FILE:opd>)
