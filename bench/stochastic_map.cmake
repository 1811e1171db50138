# The stochastic map's operations against the state dimension (stochastic_map_bench.cc).
smap_add_benchmark(bench_stochastic_map SOURCES stochastic_map_bench.cc LIBS smap::stochastic_map)
