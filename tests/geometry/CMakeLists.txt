smap_add_test_suite(smap_geometry_tests
  SOURCES types3_test.cc euler_zyz_test.cc rpy_test.cc pose3_test.cc point3_test.cc errors3_test.cc
  LIBS smap::geometry Ceres::ceres)
