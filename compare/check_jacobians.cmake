# `smap check-jacobians` (compare/jacobian_catalog.h, compare/graph_jacobians.h): library
# target smap_check_jacobians; included from compare/CMakeLists.txt. The catalogue is split
# over several sources so that its autodiff instantiations compile in parallel.
add_library(smap_check_jacobians STATIC
  ${CMAKE_CURRENT_LIST_DIR}/jacobian_catalog.cc
  ${CMAKE_CURRENT_LIST_DIR}/catalogue_geometry2.cc
  ${CMAKE_CURRENT_LIST_DIR}/catalogue_geometry3.cc
  ${CMAKE_CURRENT_LIST_DIR}/catalogue_angles.cc
  ${CMAKE_CURRENT_LIST_DIR}/catalogue_models.cc
  ${CMAKE_CURRENT_LIST_DIR}/catalogue_costs.cc
  ${CMAKE_CURRENT_LIST_DIR}/graph_jacobians.cc
)
add_library(smap::check_jacobians ALIAS smap_check_jacobians)
target_include_directories(smap_check_jacobians PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(smap_check_jacobians
  PUBLIC smap::compare smap::stochastic_map smap::batch_ls smap::datasets Ceres::ceres
  PRIVATE nlohmann_json::nlohmann_json $<BUILD_INTERFACE:smap_warnings>)

if(TARGET smap)
  target_sources(smap PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cli/check_jacobians.cc)
  target_link_libraries(smap PRIVATE smap_check_jacobians)
endif()
