# capsule::mission: the end-to-end job (plan -> refine -> simulate -> report) and the
# adapters between maps/ocp and the closed-loop simulator.
capsule_add_module(mission
  SOURCES
    src/sim_adapters.cc
  PUBLIC_DEPS capsule::control capsule::maps capsule::ocp)
