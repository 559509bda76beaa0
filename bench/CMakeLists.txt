# saic_bench: Google Benchmark micro benchmarks of the core (see README.md).
add_executable(saic_bench
  bench_learning.cc
  bench_evaluation.cc)
target_link_libraries(saic_bench PRIVATE saic::core benchmark::benchmark_main)
saic_set_warnings(saic_bench)

# cpu_probe: whether the CPU is there and how fast it runs, over time (the soak's control).
add_executable(saic_cpu_probe cpu_probe.cc)
target_link_libraries(saic_cpu_probe PRIVATE CLI11::CLI11)
saic_set_warnings(saic_cpu_probe)
