# Tests of compare/cli/: the `smap` command line, run as a subprocess.
smap_add_cli_test_suite(smap_cli_tests
  SOURCES
    compare_online_test.cc
    heap_test.cc
    info_test.cc
    simulate_test.cc
    solve_compare_test.cc
    version_test.cc
  LIBS nlohmann_json::nlohmann_json smap::datasets)
if(SMAP_STATIC_CLI_READY)
  set_property(SOURCE version_test.cc APPEND PROPERTY COMPILE_DEFINITIONS SMAP_CLI_STATIC_BLAS=1)
endif()
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[a-z,]*(address|thread)")
  # compare/cli/heap.cc leaves a sanitizer's allocator alone.
  set_property(SOURCE heap_test.cc APPEND PROPERTY COMPILE_DEFINITIONS SMAP_CLI_SANITIZED=1)
endif()
