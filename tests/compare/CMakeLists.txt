# Tests of compare/: the `smap` command line, run as a subprocess.
smap_add_test_suite(smap_cli_tests
  SOURCES
    info_test.cc
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(smap_cli_tests smap)
target_compile_definitions(smap_cli_tests PRIVATE SMAP_EXECUTABLE="$<TARGET_FILE:smap>")
