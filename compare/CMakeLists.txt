# compare/: metrics, reports and the `smap` command line.
include(${PROJECT_SOURCE_DIR}/cmake/SmapModule.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/report.cmake)
add_executable(smap
  cli/main.cc
  cli/info.cc
)
target_link_libraries(smap PRIVATE smap::datasets CLI11::CLI11 nlohmann_json::nlohmann_json
                      smap_warnings)
install(TARGETS smap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
include(${CMAKE_CURRENT_SOURCE_DIR}/study.cmake)
