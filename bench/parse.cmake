# Graph file parsing throughput (bytes/second) on the largest public datasets.
smap_add_benchmark(bench_parse SOURCES parse_bench.cc LIBS smap::datasets)
