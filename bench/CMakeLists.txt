# saic_bench: Google Benchmark micro benchmarks of the core (see README.md).
add_executable(saic_bench
  bench_learning.cc
  bench_evaluation.cc)
target_link_libraries(saic_bench PRIVATE saic::core benchmark::benchmark_main)
saic_set_warnings(saic_bench)
