# compare/: metrics, reports and the smap command line (see CMakeLists.txt.planned).
include(${CMAKE_CURRENT_SOURCE_DIR}/report.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/study.cmake)
