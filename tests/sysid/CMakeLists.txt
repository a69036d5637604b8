capsule_add_gtest(ulog_test SOURCES ulog_test.cc DEPS capsule::logs LABELS sysid)
capsule_add_gtest(ulog_shared_logs_test SOURCES ulog_shared_logs_test.cc DEPS capsule::logs LABELS sysid)
