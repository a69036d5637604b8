capsule_add_gtest(ulog_test SOURCES ulog_test.cc DEPS capsule::logs LABELS sysid)
capsule_add_gtest(ulog_shared_logs_test SOURCES ulog_shared_logs_test.cc DEPS capsule::logs LABELS sysid)
capsule_add_gtest(flight_csv_test SOURCES flight_csv_test.cc DEPS capsule::logs LABELS sysid)
capsule_add_gtest(log_series_test SOURCES log_series_test.cc DEPS capsule::logs LABELS sysid)
