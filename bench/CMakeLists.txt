# Google Benchmark programs; results quoted in bench/RESULTS.md.
# smap_add_benchmark(NAME SOURCES... LIBS ...)
function(smap_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark smap_warnings)
  target_compile_definitions(${name} PRIVATE SMAP_DATA_DIR="${PROJECT_SOURCE_DIR}/datasets/data")
endfunction()

file(GLOB smap_bench_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(part ${smap_bench_parts})
  include(${part})
endforeach()
