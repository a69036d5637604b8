capsule_add_gtest(mode_test SOURCES mode_test.cc DEPS capsule::formats LABELS formats)
capsule_add_gtest(formats_trajectory_test SOURCES trajectory_test.cc DEPS capsule::formats LABELS formats)
capsule_add_gtest(formats_setpoint_clock_test SOURCES setpoint_clock_test.cc DEPS capsule::formats LABELS formats)
capsule_add_gtest(formats_output_file_test SOURCES output_file_test.cc DEPS capsule::formats LABELS formats)
