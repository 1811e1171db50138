# compare/: metrics, reports and the `smap` command line.
include(${PROJECT_SOURCE_DIR}/cmake/SmapModule.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/report.cmake)

# compare/runner.h: one named solver run in the metrics' solver-neutral form.
add_library(smap_runner STATIC runner.cc)
add_library(smap::runner ALIAS smap_runner)
set_target_properties(smap_runner PROPERTIES EXPORT_NAME runner POSITION_INDEPENDENT_CODE ON)
target_link_libraries(smap_runner
  PUBLIC smap::compare smap::stochastic_map smap::batch_ls
  PRIVATE $<BUILD_INTERFACE:smap_warnings>)
install(TARGETS smap_runner EXPORT smapTargets)
install(FILES runner.h resources.h DESTINATION ${SMAP_INCLUDE_INSTALL_DIR}/compare)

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

add_executable(smap
  cli/main.cc
  cli/common.cc
  cli/info.cc
  cli/solve.cc
  cli/compare.cc
  cli/montecarlo.cc
  cli/paper_figures.cc
)
target_link_libraries(smap PRIVATE smap::runner smap::datasets CLI11::CLI11
                      nlohmann_json::nlohmann_json smap_warnings)
target_compile_definitions(smap PRIVATE
  SMAP_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/plot_report.py"
  SMAP_PAPER_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/plot_paper.py"
  SMAP_PLOT_PYTHON="${smap_plot_python}")
install(TARGETS smap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot_report.py
                 ${PROJECT_SOURCE_DIR}/scripts/plot_paper.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/smap)
include(${CMAKE_CURRENT_SOURCE_DIR}/study.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/check_jacobians.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/bench.cmake)
