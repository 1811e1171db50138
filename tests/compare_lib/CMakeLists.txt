# Tests of compare/metrics.h and compare/report.h, and of scripts/plot_report.py on a
# report written by a small program.
smap_add_test_suite(smap_compare_tests
  SOURCES metrics_test.cc report_test.cc
  LIBS smap::compare)

add_executable(smap_write_sample_report write_sample_report.cc)
target_link_libraries(smap_write_sample_report PRIVATE smap::compare smap_warnings)
add_dependencies(smap_compare_tests smap_write_sample_report)

# SMAP_PLOT_PYTHON: the python3 with matplotlib that compare/CMakeLists.txt found.
if(SMAP_PLOT_PYTHON)
  set(plot_python ${SMAP_PLOT_PYTHON})
else()
  set(plot_python python3)
endif()
add_test(NAME compare_lib.plot_report
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/plot_report_test.sh
                 $<TARGET_FILE:smap_write_sample_report> ${plot_python}
                 ${PROJECT_SOURCE_DIR}/scripts/plot_report.py
                 ${CMAKE_CURRENT_BINARY_DIR}/plot_report_test)
set_tests_properties(compare_lib.plot_report PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
