find_package(Ceres REQUIRED)
capsule_add_gtest(mixer_test SOURCES mixer_test.cc DEPS capsule::dynamics LABELS dynamics)
capsule_add_gtest(models_test SOURCES models_test.cc DEPS capsule::dynamics LABELS dynamics)
capsule_add_gtest(derivatives_test SOURCES derivatives_test.cc DEPS capsule::dynamics Ceres::ceres LABELS dynamics)
