# Tests of compare/: the `smap` command line, run as a subprocess.
smap_add_test_suite(smap_compare_tests
  SOURCES
    info_test.cc
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(smap_compare_tests smap)
target_compile_definitions(smap_compare_tests PRIVATE SMAP_EXECUTABLE="$<TARGET_FILE:smap>")
