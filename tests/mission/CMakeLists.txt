capsule_add_gtest(mission_adapters_test SOURCES sim_adapters_test.cc DEPS capsule::mission LABELS mission)
