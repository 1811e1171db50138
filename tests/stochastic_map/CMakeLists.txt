smap_add_test_suite(smap_stochastic_map_tests
  SOURCES
    stochastic_map_test.cc
  LIBS smap::stochastic_map
)
