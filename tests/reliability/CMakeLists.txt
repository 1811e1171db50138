# Tests of what smap does with bad files, failing writes and very large graphs, through the
# library and through the `smap` executable (run as a subprocess), and the fuzzers' inputs
# (fuzz/regressions/, fuzz/corpus/) replayed in the normal build. docs/RELIABILITY.md says
# which test proves which fault.
smap_add_test_suite(smap_reliability_tests
  SOURCES
    file_faults_test.cc
    fuzz_regressions_test.cc
    large_graph_test.cc
    write_faults_test.cc
    ${PROJECT_SOURCE_DIR}/fuzz/parse_check.cc
  LIBS smap::datasets)
add_dependencies(smap_reliability_tests smap)
target_compile_definitions(smap_reliability_tests PRIVATE SMAP_EXECUTABLE="$<TARGET_FILE:smap>")
