# capsule::report: figures for people (time plots through gnuplot). Knows no algorithm.
capsule_add_module(report SOURCES src/time_plot.cc PRIVATE_DEPS capsule::formats)
