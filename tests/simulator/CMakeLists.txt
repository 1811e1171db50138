# The simulator (datasets/simulator.h) and the paper's §6 propagation study
# (compare/propagation_study.h), which draws its samples from the simulator's streams.
smap_add_test_suite(smap_simulator_tests
  SOURCES simulator_test.cc propagation_study_test.cc
  LIBS smap::datasets smap::compare_study smap::geometry_autodiff)
