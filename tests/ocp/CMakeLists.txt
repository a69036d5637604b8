find_package(Ceres REQUIRED)
capsule_add_gtest(ocp_jacobian_test SOURCES jacobian_test.cc DEPS capsule::ocp LABELS ocp)
capsule_add_gtest(ocp_flight_test SOURCES flight_test.cc DEPS capsule::ocp LABELS ocp)
