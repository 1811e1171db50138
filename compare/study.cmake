# The paper's §6 propagation study (compare/propagation_study.h): library target
# smap_compare_study; included from compare/CMakeLists.txt.
add_library(smap_compare_study STATIC ${CMAKE_CURRENT_LIST_DIR}/propagation_study.cc)
add_library(smap::compare_study ALIAS smap_compare_study)
target_include_directories(smap_compare_study PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(smap_compare_study PUBLIC smap::datasets PRIVATE smap::geometry_autodiff
                      $<BUILD_INTERFACE:smap_warnings>)

# Its `smap paper-claims` subcommand and `smap simulate` join the smap executable.
if(TARGET smap)
  target_sources(smap PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cli/simulate.cc
                              ${CMAKE_CURRENT_LIST_DIR}/cli/paper_claims.cc)
  target_link_libraries(smap PRIVATE smap_compare_study)
endif()
