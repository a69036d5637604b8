# Benchmark programs. Each prints a table; bench/run runs them all.
# Each module's benchmarks add their own lines below.
# sysid: ULog parsing throughput on the shared logs, flight-log CSV reading, fit time.
add_executable(sysid_bench sysid_bench.cc)
target_include_directories(sysid_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/sysid)
target_link_libraries(sysid_bench PRIVATE capsule::sysid capsule::dynamics benchmark::benchmark)
# maps: load, ground model, distance field and peak memory on hills of 50/100/200 m.
add_executable(maps_bench maps_bench.cc)
target_link_libraries(maps_bench PRIVATE capsule::maps)
# firmware_bridge: codec throughput beside node-mavlink's, setpoint jitter at 50/100 Hz,
# setpoint rate over a 57600-baud pseudo-terminal.
add_executable(bridge_bench bridge_bench.cc)
target_link_libraries(bridge_bench PRIVATE capsule::firmware_bridge Threads::Threads)
target_compile_definitions(bridge_bench PRIVATE CAPSULE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CAPSULE_BINARY_DIR="${PROJECT_BINARY_DIR}")
# control: closed-loop simulation speed, x real time, per scenario.
add_executable(sim_bench sim_bench.cc)
target_link_libraries(sim_bench PRIVATE capsule::control)
# maps_bench also times dynamicEDT3D (Debian libdynamicedt3d-dev) on the same maps.
find_package(octomap REQUIRED)
find_package(dynamicEDT3D REQUIRED)
target_link_libraries(maps_bench PRIVATE dynamicedt3d octomap octomath)
# planner: OMPL vs the lattice optimum (first solution, within 2 %, ratio after 1/2/5 s), lattice time and memory, planner comparison, hybrid vs pure flight; shipped maps and 200 m hills.
add_executable(planner_bench planner_bench.cc)
target_link_libraries(planner_bench PRIVATE capsule::planner capsule::maps capsule::robot)
target_compile_definitions(planner_bench PRIVATE CAPSULE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# ocp: solve time, iterations and size of a 10 s flight segment (100 knots) and a 50 m wheel segment.
add_executable(ocp_bench ocp_bench.cc)
target_link_libraries(ocp_bench PRIVATE capsule::ocp capsule::robot)
# mission energy: plan / optimizer / simulated per segment on every shipped scenario that flies.
add_executable(energy_bench energy_bench.cc)
target_link_libraries(energy_bench PRIVATE capsule::mission capsule::planner capsule::robot)
target_compile_definitions(energy_bench PRIVATE CAPSULE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
