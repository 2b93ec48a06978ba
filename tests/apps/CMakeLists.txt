# The real binary, driven from a shell script: outputs read back, error paths.
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:opd>)
set_tests_properties(cli PROPERTIES ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
# A polygonal-FE client of mesh.txt: lowest-order VEM for a Poisson problem,
# converging at the method's rates on three opd meshes (needs numpy; Debian's
# interpreter has it with python3-meshio).
if(EXISTS /usr/bin/python3)
  add_test(NAME mesh_vem_poisson COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/../mesh/vem_poisson.py $<TARGET_FILE:opd>)
  set_tests_properties(mesh_vem_poisson PROPERTIES ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endif()
# Meaningless runs, --resume and -n with a start, Ctrl-C at several
# points, report.json and a reused output directory, --help and opd fields.
add_test(NAME cli_runs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_runs.sh $<TARGET_FILE:opd>)
