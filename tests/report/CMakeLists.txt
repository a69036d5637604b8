capsule_add_gtest(time_plot_test SOURCES time_plot_test.cc DEPS capsule::report LABELS report)
