# Tests of what smap does with bad files, failing writes, very large graphs, numerical
# faults in the solvers, interrupts and endless inputs, through the library and through
# the `smap` executable (run as a subprocess), and the fuzzers' inputs (fuzz/regressions/,
# fuzz/corpus/) replayed in the normal build. docs/RELIABILITY.md says which test proves
# which fault.
smap_add_test_suite(smap_reliability_tests
  SOURCES
    file_faults_test.cc
    fuzz_regressions_test.cc
    interrupt_test.cc
    large_graph_test.cc
    numerical_faults_test.cc
    resource_faults_test.cc
    write_faults_test.cc
    ${PROJECT_SOURCE_DIR}/fuzz/parse_check.cc
  LIBS smap::datasets smap::stochastic_map smap::batch_ls nlohmann_json::nlohmann_json)
add_dependencies(smap_reliability_tests smap)
target_compile_definitions(smap_reliability_tests PRIVATE SMAP_EXECUTABLE="$<TARGET_FILE:smap>")
