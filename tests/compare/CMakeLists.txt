# Tests of compare/: the `smap` command line, run as a subprocess.
smap_add_test_suite(smap_cli_tests
  SOURCES
    info_test.cc
    solve_compare_test.cc
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(smap_cli_tests smap)
target_compile_definitions(smap_cli_tests PRIVATE SMAP_EXECUTABLE="$<TARGET_FILE:smap>")

# `smap paper-figures`: the numbers of the paper's Figs. 1-4 and 6 against §5's formulas,
# and the figures drawn by scripts/plot_paper.py (skipped without matplotlib).
smap_add_test_suite(smap_paper_figures_tests
  SOURCES
    paper_figures_test.cc
  LIBS nlohmann_json::nlohmann_json Eigen3::Eigen)
add_dependencies(smap_paper_figures_tests smap)
target_compile_definitions(smap_paper_figures_tests PRIVATE SMAP_EXECUTABLE="$<TARGET_FILE:smap>")
if(SMAP_PLOT_PYTHON)
  set(paper_plot_python ${SMAP_PLOT_PYTHON})
else()
  set(paper_plot_python python3)
endif()
add_test(NAME compare.paper_figures_plot
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/paper_figures_plot_test.sh $<TARGET_FILE:smap>
                 ${paper_plot_python} ${PROJECT_SOURCE_DIR}/scripts/plot_paper.py
                 ${CMAKE_CURRENT_BINARY_DIR}/paper_figures_plot_test)
set_tests_properties(compare.paper_figures_plot PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
include(${CMAKE_CURRENT_SOURCE_DIR}/check_jacobians.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/bench.cmake)
