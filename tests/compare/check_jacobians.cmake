# `smap check-jacobians`: the catalogue machinery and the graph comparison as a library
# (jacobian_catalog_test.cc, graph_jacobians_test.cc), the command as a subprocess
# (check_jacobians_test.cc). Included from tests/compare/CMakeLists.txt.
smap_add_test_suite(smap_check_jacobians_tests
  SOURCES
    ${CMAKE_CURRENT_LIST_DIR}/jacobian_catalog_test.cc
    ${CMAKE_CURRENT_LIST_DIR}/graph_jacobians_test.cc
    ${CMAKE_CURRENT_LIST_DIR}/check_jacobians_test.cc
  LIBS smap::check_jacobians nlohmann_json::nlohmann_json)
add_dependencies(smap_check_jacobians_tests smap)
target_compile_definitions(smap_check_jacobians_tests PRIVATE
                           SMAP_EXECUTABLE="$<TARGET_FILE:smap>")
