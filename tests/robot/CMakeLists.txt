capsule_add_gtest(robot_file_test SOURCES robot_file_test.cc DEPS capsule::robot LABELS robot)
