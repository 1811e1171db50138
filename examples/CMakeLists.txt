# Examples of smap used as a library. Built inside the smap tree (add_subdirectory(examples)
# in the top-level CMakeLists.txt), or on their own against an installed smap:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<smap install prefix>
if(NOT TARGET smap::geometry)
  cmake_minimum_required(VERSION 3.25)
  project(smap_examples LANGUAGES CXX)
  find_package(smap REQUIRED)  # brings Eigen, Ceres and Boost
endif()

# check_my_model: geometry/jacobian_check.h on a user's range-bearing model. The check
# needs Ceres' jet.h, so it links Ceres::ceres next to the Eigen-only smap::geometry.
add_executable(check_my_model check_my_model.cc)
target_link_libraries(check_my_model PRIVATE smap::geometry Ceres::ceres)
target_compile_features(check_my_model PRIVATE cxx_std_17)
if(TARGET smap_warnings)
  target_link_libraries(check_my_model PRIVATE smap_warnings)
endif()

# Further examples, one <module>.cmake file each.
file(GLOB smap_example_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(part ${smap_example_parts})
  include(${part})
endforeach()
