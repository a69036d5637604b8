capsule_add_gtest(planner_cost_test SOURCES cost_model_test.cc DEPS capsule::planner capsule::robot LABELS planner)
capsule_add_gtest(planner_plan_file_test SOURCES plan_file_test.cc DEPS capsule::planner capsule::robot LABELS planner)
capsule_add_gtest(planner_lattice_test SOURCES lattice_test.cc DEPS capsule::planner capsule::maps capsule::robot LABELS planner)
