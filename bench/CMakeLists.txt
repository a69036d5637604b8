# Benchmark programs. Each prints a table; bench/run runs them all.
# Each module's benchmarks add their own lines below.
