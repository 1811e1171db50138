smap_add_test_suite(smap_geometry_tests
  SOURCES euler_zyz_test.cc rpy_test.cc
  LIBS smap::geometry Ceres::ceres)
