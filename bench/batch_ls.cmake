# Batch least squares: cost-function evaluation, solves and marginal covariances on the
# shared datasets; --smap_table writes the tables of bench/RESULTS.md.
smap_add_benchmark(bench_batch_ls SOURCES batch_ls_bench.cc LIBS smap::batch_ls)
