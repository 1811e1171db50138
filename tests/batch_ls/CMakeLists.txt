smap_add_test_suite(smap_batch_ls_tests
  SOURCES
    cost_functions_test.cc
    covariance_test.cc
    fixed_lag_test.cc
    incremental_test.cc
    initialization_test.cc
    linear_algebra_test.cc
    manifolds_test.cc
    output_test.cc
    problem_test.cc
    solve_test.cc
    solver_options_test.cc
  LIBS smap::batch_ls GTest::gmock)
if(SMAP_BLAS_FIRST AND SMAP_BLAS_LIBRARY)
  set_property(SOURCE linear_algebra_test.cc APPEND PROPERTY COMPILE_DEFINITIONS
               SMAP_LINKED_BLAS="${SMAP_BLAS_LIBRARY}")
endif()
