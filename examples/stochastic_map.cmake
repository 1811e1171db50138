# paper_example: the paper's developed example (§5, Steps 1-4) and the rectangle (Fig. 6)
# on the stochastic map, printed step by step.
add_executable(paper_example ${CMAKE_CURRENT_LIST_DIR}/paper_example.cc)
target_link_libraries(paper_example PRIVATE smap::stochastic_map)
target_compile_features(paper_example PRIVATE cxx_std_17)
if(TARGET smap_warnings)
  target_link_libraries(paper_example PRIVATE smap_warnings)
endif()
