# Accuracy-against-cost sweeps (compare/sweep.h): library target smap_sweep, and the
# `smap bench` subcommand (compare/cli/bench.cc) with its chart script
# scripts/plot_bench.py; included from compare/CMakeLists.txt.
add_library(smap_sweep STATIC ${CMAKE_CURRENT_LIST_DIR}/sweep.cc)
add_library(smap::sweep ALIAS smap_sweep)
set_target_properties(smap_sweep PROPERTIES EXPORT_NAME sweep POSITION_INDEPENDENT_CODE ON)
target_include_directories(smap_sweep PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(smap_sweep PUBLIC smap::runner smap::datasets nlohmann_json::nlohmann_json
                      PRIVATE $<BUILD_INTERFACE:smap_warnings>)

if(TARGET smap)
  target_sources(smap PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cli/bench.cc)
  target_link_libraries(smap PRIVATE smap_sweep)
  set_property(SOURCE ${CMAKE_CURRENT_LIST_DIR}/cli/bench.cc APPEND PROPERTY COMPILE_DEFINITIONS
               SMAP_BENCH_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/plot_bench.py"
               SMAP_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/datasets/data")
  install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot_bench.py DESTINATION ${CMAKE_INSTALL_DATADIR}/smap)
endif()
