capsule_add_gtest(controllers_test SOURCES controllers_test.cc DEPS capsule::control LABELS control)
capsule_add_gtest(simulator_test SOURCES simulator_test.cc DEPS capsule::control LABELS control)
capsule_add_gtest(follower_test SOURCES follower_test.cc DEPS capsule::control LABELS control)
capsule_add_gtest(contact_test SOURCES contact_test.cc DEPS capsule::control LABELS control)
