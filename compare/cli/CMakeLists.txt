# compare/cli/: the `smap` command line, one file per subcommand (command.h lists them). It
# owns argument parsing, messages and exit codes, never an estimator or a metric: it may
# include every library of compare/ and below.

# The plots need matplotlib and numpy: take the first python3 that has both (the one on
# PATH, then Debian's), else PATH's python3 (the plot step then says what is missing).
if(NOT SMAP_PLOT_PYTHON)
  find_program(SMAP_PYTHON3_ON_PATH python3)
  foreach(py ${SMAP_PYTHON3_ON_PATH} /usr/bin/python3)
    execute_process(COMMAND ${py} -c "import matplotlib, numpy" RESULT_VARIABLE rc
                    OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      set(SMAP_PLOT_PYTHON ${py} CACHE FILEPATH "python3 with matplotlib for the report plots")
      break()
    endif()
  endforeach()
endif()
if(SMAP_PLOT_PYTHON)
  set(smap_plot_python ${SMAP_PLOT_PYTHON})
else()
  set(smap_plot_python python3)
endif()

# What the subcommands share (graph input, solver flags, running the solvers, the graph
# description), also linked by the Python module (python/) so that it runs the very code
# the CLI runs.
add_library(smap_cli_common STATIC common.cc graph_info.cc)
set_target_properties(smap_cli_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(smap_cli_common
  PUBLIC smap::runner smap::datasets CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE smap_warnings)

add_executable(smap
  main.cc
  blas_threads.cc
  heap.cc
  info.cc
  solve.cc
  compare.cc
  montecarlo.cc
  paper_figures.cc
  paper_claims.cc
  simulate.cc
  check_jacobians.cc
  bench.cc
)
target_link_libraries(smap PRIVATE smap_cli_common smap::runner smap::datasets smap_compare_study
                      smap_check_jacobians smap_sweep CLI11::CLI11 nlohmann_json::nlohmann_json
                      smap_warnings)
# Ceres' dependencies and OpenBLAS linked in: ~11 ms less start-up (cmake/StaticCli.cmake).
smap_link_static_dependencies(smap)
if(SMAP_STATIC_CLI_READY)
  set_property(SOURCE blas_threads.cc APPEND PROPERTY COMPILE_DEFINITIONS SMAP_STATIC_BLAS=1)
endif()
target_compile_definitions(smap PRIVATE
  SMAP_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/plot_report.py"
  SMAP_PAPER_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/plot_paper.py"
  SMAP_PLOT_PYTHON="${smap_plot_python}")
if(NOT SMAP_SANITIZE_TOOLS)
  set_property(SOURCE check_jacobians.cc paper_figures.cc paper_claims.cc montecarlo.cc
               APPEND PROPERTY COMPILE_OPTIONS -fno-sanitize=all)
endif()
set_property(SOURCE bench.cc APPEND PROPERTY COMPILE_DEFINITIONS
             SMAP_BENCH_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/plot_bench.py"
             SMAP_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/datasets/data")
install(TARGETS smap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot_report.py
                 ${PROJECT_SOURCE_DIR}/scripts/plot_paper.py
                 ${PROJECT_SOURCE_DIR}/scripts/plot_bench.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/smap)
