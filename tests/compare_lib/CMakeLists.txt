# Tests of compare/metrics.h and compare/report.h, and of scripts/plot_report.py on a
# report written by a small program.
smap_add_test_suite(smap_compare_tests
  SOURCES metrics_test.cc report_test.cc
  LIBS smap::compare)

add_executable(smap_write_sample_report write_sample_report.cc)
target_link_libraries(smap_write_sample_report PRIVATE smap::compare smap_warnings)
add_dependencies(smap_compare_tests smap_write_sample_report)

# The plots need matplotlib and numpy: take the first python3 that has both (the one on
# PATH, then Debian's), else PATH's python3 and let the test skip with a message.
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
