#include "capsule/report/time_plot.h"

#include <sys/stat.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include "support/error_text.h"

namespace capsule::report {
namespace {

TimeFigure SineFigure() {
  TimeFigure f;
  f.title = "test figure with 'quotes'";
  Series s{"sin", {}, {}};
  for (int i = 0; i < 100; ++i) {
    s.t_s.push_back(0.1 * i);
    s.y.push_back(std::sin(0.1 * i));
  }
  f.panels.push_back({"value (1)", {s}, false});
  f.panels.push_back({"power (W)", {Series{"flat", {0, 1}, {5, 5}}, Series{"empty", {}, {}}}, true});
  return f;
}

// The PlotError that drawing SineFigure() gives ("" when none).
std::string SineFigureError() {
  return test_support::ErrorText<PlotError>(
      [] { WriteTimeFigurePng(SineFigure(), ::testing::TempDir() + "/never.png"); });
}

TEST(TimePlot, WritesAPng) {
  const std::string path = ::testing::TempDir() + "/capsule_time_plot_test.png";
  std::remove(path.c_str());
  WriteTimeFigurePng(SineFigure(), path);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  std::remove(path.c_str());
}

TEST(TimePlot, MismatchedSeriesIsAnError) {
  TimeFigure f = SineFigure();
  f.panels[0].series[0].y.pop_back();
  EXPECT_THROW(WriteTimeFigurePng(f, ::testing::TempDir() + "/never.png"), PlotError);
  EXPECT_THROW(WriteTimeFigurePng(TimeFigure{}, ::testing::TempDir() + "/never.png"), PlotError);
}

TEST(TimePlot, MissingGnuplotIsAClearError) {
  setenv("CAPSULE_GNUPLOT", "/nonexistent/gnuplot", 1);
  const std::string what = SineFigureError();
  EXPECT_NE(what.find("'/nonexistent/gnuplot' was not found"), std::string::npos) << what;
  EXPECT_NE(what.find("install Debian's gnuplot-nox"), std::string::npos) << what;
  unsetenv("CAPSULE_GNUPLOT");
}

// A gnuplot that runs and fails says what it printed and its exit status, and does not
// suggest installing gnuplot.
TEST(TimePlot, FailingGnuplotSaysWhatWentWrong) {
  const std::string fake = ::testing::TempDir() + "/failing_gnuplot.sh";
  {
    std::ofstream f(fake);
    f << "#!/bin/sh\necho \"line 3: unknown terminal type\"\nexit 3\n";
  }
  ASSERT_EQ(chmod(fake.c_str(), 0755), 0);
  setenv("CAPSULE_GNUPLOT", fake.c_str(), 1);
  const std::string what = SineFigureError();
  EXPECT_NE(what.find("failed drawing"), std::string::npos) << what;
  EXPECT_NE(what.find("exit status 3"), std::string::npos) << what;
  EXPECT_NE(what.find("unknown terminal type"), std::string::npos) << what;
  EXPECT_EQ(what.find("install"), std::string::npos) << what;
  unsetenv("CAPSULE_GNUPLOT");
  std::remove(fake.c_str());
}

}  // namespace
}  // namespace capsule::report
