# Benchmark programs. Each prints a table; bench/run runs them all.
# Each module's benchmarks add their own lines below.
# sysid: ULog parsing throughput on the shared logs, flight-log CSV reading.
add_executable(sysid_bench sysid_bench.cc)
target_link_libraries(sysid_bench PRIVATE capsule::logs benchmark::benchmark)
