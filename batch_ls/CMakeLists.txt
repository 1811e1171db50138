# batch_ls/: the Ceres batch least-squares solver over a datasets::Graph — problem
# construction (analytic and autodiff costs over geometry/), initial guesses, the solve,
# marginal covariances (ceres::Covariance and CHOLMOD) and trajectory output.
include(${PROJECT_SOURCE_DIR}/cmake/SmapModule.cmake)
add_library(smap_batch_ls STATIC
  cost_functions.cc
  fixed_lag.cc
  covariance.cc
  incremental.cc
  initialization.cc
  linear_algebra.cc
  manifolds.cc
  output.cc
  problem.cc
  solve.cc
)
add_library(smap::batch_ls ALIAS smap_batch_ls)
set_target_properties(smap_batch_ls PROPERTIES EXPORT_NAME batch_ls POSITION_INDEPENDENT_CODE ON)
target_include_directories(smap_batch_ls PUBLIC
  $<BUILD_INTERFACE:${SMAP_BUILD_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# CHOLMOD's headers only: its library comes with Ceres::ceres, shared or, for the `smap`
# command, static (cmake/StaticCli.cmake), and naming SuiteSparse::CHOLMOD here would put
# the shared one on every link line.
target_include_directories(smap_batch_ls PRIVATE
  $<TARGET_PROPERTY:SuiteSparse::CHOLMOD,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(smap_batch_ls
  PUBLIC smap::datasets smap::geometry Ceres::ceres
  PRIVATE ${CMAKE_DL_LIBS} $<BUILD_INTERFACE:smap_warnings>)
install(TARGETS smap_batch_ls EXPORT smapTargets)
smap_install_headers(batch_ls)
