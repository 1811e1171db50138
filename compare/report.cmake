# compare/ metrics and reports: the library behind `smap compare` (compare/metrics.h,
# compare/report.h; schema in docs/REPORT.md).
include(${PROJECT_SOURCE_DIR}/cmake/SmapModule.cmake)
add_library(smap_compare STATIC
  ${CMAKE_CURRENT_LIST_DIR}/metrics.cc
  ${CMAKE_CURRENT_LIST_DIR}/report.cc
)
add_library(smap::compare ALIAS smap_compare)
set_target_properties(smap_compare PROPERTIES EXPORT_NAME compare POSITION_INDEPENDENT_CODE ON)
target_include_directories(smap_compare PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${SMAP_INCLUDE_INSTALL_DIR}>)
target_link_libraries(smap_compare
  PUBLIC smap::datasets nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:smap_warnings>)
install(TARGETS smap_compare EXPORT smapTargets)
install(FILES ${CMAKE_CURRENT_LIST_DIR}/metrics.h ${CMAKE_CURRENT_LIST_DIR}/report.h
        DESTINATION ${SMAP_INCLUDE_INSTALL_DIR}/compare)
