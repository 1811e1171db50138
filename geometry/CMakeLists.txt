# geometry/: the paper's pose algebra (§3.2, App. A) and Gaussian propagation (§3.1).
# Header-only, Eigen (and Boost.Math for chi-square quantiles) alone.
include(${PROJECT_SOURCE_DIR}/cmake/SmapModule.cmake)
add_library(smap_geometry INTERFACE)
add_library(smap::geometry ALIAS smap_geometry)
set_target_properties(smap_geometry PROPERTIES EXPORT_NAME geometry)
target_include_directories(smap_geometry INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${SMAP_INCLUDE_INSTALL_DIR}>)
target_link_libraries(smap_geometry INTERFACE Eigen3::Eigen Boost::headers)
target_compile_features(smap_geometry INTERFACE cxx_std_17)
install(TARGETS smap_geometry EXPORT smapTargets)
smap_install_headers(geometry)
