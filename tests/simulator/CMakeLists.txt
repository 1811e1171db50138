# The simulator (datasets/simulator.h).
smap_add_test_suite(smap_simulator_tests
  SOURCES simulator_test.cc
  LIBS smap::datasets)
