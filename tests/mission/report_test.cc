// The mission report (mission/report.h) on the incline_cliff mission: self-contained,
// its embedded PNGs decode, and in headless Chromium it loads without console messages
// and its screenshot shows the figures.
//
// "Shows the figures": the screenshot's share of colourful pixels (max - min channel
// > 60 of 255: the map's greens and reds, the path's blue and orange, the plot lines)
// against the same page with its images removed. Measured when written (Chromium 156,
// 1200 x 3000 window): 4.5 % with the figures, 0.18 % without (the status badge);
// bound: at least 2 % and 5 x the page without figures.
#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <sys/wait.h>

#include <cairo.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "capsule/mission/mission.h"
#include "capsule/mission/report.h"
#include "capsule/robot/robot_file.h"
#include "support/test_text.h"

namespace capsule::mission {
namespace {

namespace fs = std::filesystem;

using test_support::ReadText;

std::string Decode64(const std::string& text) {
  std::string out(3 * text.size() / 4 + 3, '\0');
  const int n = EVP_DecodeBlock(reinterpret_cast<unsigned char*>(out.data()),
                                reinterpret_cast<const unsigned char*>(text.data()), static_cast<int>(text.size()));
  if (n < 0) return "";
  size_t pad = 0;
  if (!text.empty() && text.back() == '=') ++pad;
  if (text.size() > 1 && text[text.size() - 2] == '=') ++pad;
  out.resize(n - pad);
  return out;
}

struct PngBytes {
  const std::string* bytes;
  size_t at = 0;
};
cairo_status_t ReadPng(void* closure, unsigned char* data, unsigned int length) {
  auto* r = static_cast<PngBytes*>(closure);
  if (r->at + length > r->bytes->size()) return CAIRO_STATUS_READ_ERROR;
  std::memcpy(data, r->bytes->data() + r->at, length);
  r->at += length;
  return CAIRO_STATUS_SUCCESS;
}

// Share of pixels whose channels differ by more than 60 (of 255); -1 if unreadable.
double ColourfulShare(cairo_surface_t* s) {
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) return -1;
  cairo_surface_flush(s);
  const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* d = cairo_image_surface_get_data(s);
  long colourful = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const unsigned char* p = d + y * stride + 4 * x;  // B G R A (native endian ARGB32)
      const int mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
      if (mx - mn > 60) ++colourful;
    }
  }
  return static_cast<double>(colourful) / (static_cast<double>(w) * h);
}

std::string Chromium() {
  if (const char* c = std::getenv("CAPSULE_CHROMIUM")) return c;
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    if (std::system((std::string("command -v ") + name + " > /dev/null 2>&1").c_str()) == 0) return name;
  }
  return "";
}

// The values of every src="..." attribute (std::regex overflows its stack on the
// megabyte-long data URIs).
std::vector<std::string> SrcValues(const std::string& html) {
  std::vector<std::string> out;
  const std::string key = "src=\"";
  for (size_t at = html.find(key); at != std::string::npos; at = html.find(key, at + 1)) {
    const size_t begin = at + key.size(), end = html.find('"', begin);
    if (end == std::string::npos) break;
    out.push_back(html.substr(begin, end - begin));
  }
  return out;
}

// The page with every <img ...> replaced by a word.
std::string WithoutImages(const std::string& html) {
  std::string out;
  size_t from = 0;
  for (size_t at = html.find("<img "); at != std::string::npos; at = html.find("<img ", from)) {
    out += html.substr(from, at - from) + "[image]";
    const size_t end = html.find('>', at);
    from = end == std::string::npos ? html.size() : end + 1;
  }
  return out + html.substr(from);
}

int RunShell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The default mission run into its own folder (CTest runs each TEST in its own
// process, possibly at the same time).
struct ReportRun {
  fs::path dir;
  MissionOutcome outcome;
};
ReportRun RunInto(const std::string& tag) {
  ReportRun r;
  r.dir = fs::path(CAPSULE_BINARY_DIR) / "tests" / "mission" / ("out_report_" + tag);
  fs::remove_all(r.dir);
  MissionConfig c;
  c.map_path = std::string(CAPSULE_SOURCE_DIR) + "/" + kDefaultMapRelativePath;
  c.start = DefaultStart();
  c.goal = DefaultGoal();
  c.out_dir = r.dir.string();
  r.outcome = RunMission(robot::LoadRobot(""), c);
  return r;
}

// Headless Chromium: `what` is --dump-dom or --screenshot=FILE; stdout to `out`, stderr
// (the log, with the page's console messages) to `log`.
int Browse(const std::string& chromium, const std::string& what, const fs::path& page, const fs::path& out,
           const fs::path& log) {
  const fs::path profile = page.parent_path() / ("profile_" + page.stem().string());
  return RunShell(chromium + " --headless --disable-gpu --no-sandbox --enable-logging=stderr --v=0 --user-data-dir=" +
                  profile.string() + " --window-size=1200,3000 " + what + " file://" + fs::absolute(page).string() +
                  " > " + out.string() + " 2> " + log.string());
}

TEST(Base64, Rfc4648Vectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Decode64(Base64(std::string("\0\xff\x10", 3))), std::string("\0\xff\x10", 3));
}

TEST(Report, IsSelfContainedAndItsFiguresDecode) {
  const ReportRun run = RunInto("decode");
  const MissionOutcome* outcome = &run.outcome;
  ASSERT_EQ(outcome->status, MissionStatus::kCompleted) << outcome->message;
  ASSERT_FALSE(outcome->files.report_html.empty());
  const std::string html = ReadText(outcome->files.report_html);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  int images = 0;
  for (const std::string& value : SrcValues(html)) {
    const std::string prefix = "data:image/png;base64,";
    ASSERT_EQ(value.rfind(prefix, 0), 0u) << "not an embedded PNG: " << value.substr(0, 60);
    const std::string png = Decode64(value.substr(prefix.size()));
    PngBytes reader{&png};
    cairo_surface_t* s = cairo_image_surface_create_from_png_stream(ReadPng, &reader);
    EXPECT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS) << "image " << images;
    EXPECT_GE(cairo_image_surface_get_width(s), 500) << "image " << images;
    EXPECT_GE(cairo_image_surface_get_height(s), 300) << "image " << images;
    cairo_surface_destroy(s);
    ++images;
  }
  EXPECT_EQ(images, 3);  // the plan picture, the time plots, the tracking error
  for (const char* heading : {"Summary", "The path", "The simulated flight over time", "Simulated energy by onboard mode",
                              "Plan and planner", "Optimizer (Ipopt) per segment",
                              "Simulated tracking and energy per segment"}) {
    EXPECT_NE(html.find(heading), std::string::npos) << heading;
  }
}

TEST(Report, LoadsInHeadlessChromiumWithoutConsoleMessagesAndShowsTheFigures) {
  const std::string chromium = Chromium();
  if (chromium.empty()) GTEST_SKIP() << "no chromium on PATH (Debian package chromium; or set CAPSULE_CHROMIUM)";
  const ReportRun run = RunInto("chromium");
  const MissionOutcome* outcome = &run.outcome;
  const fs::path& dir = run.dir;
  ASSERT_EQ(outcome->status, MissionStatus::kCompleted) << outcome->message;
  const fs::path page = outcome->files.report_html;

  // The console check can fail: a page with a console error and a script error.
  const fs::path bad = dir / "bad.html";
  std::ofstream(bad) << "<!DOCTYPE html><html><body><script>console.error('boom'); no_such();</script></body></html>";
  ASSERT_EQ(Browse(chromium, "--dump-dom", bad, dir / "bad_dom.html", dir / "bad_log.txt"), 0);
  EXPECT_NE(ReadText(dir / "bad_log.txt").find("CONSOLE"), std::string::npos) << "chromium logs no console lines";

  ASSERT_EQ(Browse(chromium, "--dump-dom", page, dir / "dom.html", dir / "dom_log.txt"), 0);
  const std::string log = ReadText(dir / "dom_log.txt");
  EXPECT_EQ(log.find("CONSOLE"), std::string::npos) << log;
  EXPECT_NE(ReadText(dir / "dom.html").find("<img"), std::string::npos);

  // Screenshots: the report, and the same page with its images removed.
  const fs::path shot = dir / "screenshot.png", bare_shot = dir / "screenshot_no_images.png";
  ASSERT_EQ(Browse(chromium, "--screenshot=" + shot.string(), page, dir / "shot_out.txt", dir / "shot_log.txt"), 0);
  const fs::path bare = dir / "no_images.html";
  std::ofstream(bare) << WithoutImages(ReadText(page));
  ASSERT_EQ(Browse(chromium, "--screenshot=" + bare_shot.string(), bare, dir / "bare_out.txt",
                   dir / "bare_log.txt"), 0);
  cairo_surface_t* a = cairo_image_surface_create_from_png(shot.c_str());
  cairo_surface_t* b = cairo_image_surface_create_from_png(bare_shot.c_str());
  const double with = ColourfulShare(a), without = ColourfulShare(b);
  cairo_surface_destroy(a);
  cairo_surface_destroy(b);
  std::printf("colourful pixels: %.2f %% with the figures, %.2f %% without\n", 100 * with, 100 * without);
  ASSERT_GE(with, 0) << "screenshot unreadable: " << shot;
  ASSERT_GE(without, 0) << "screenshot unreadable: " << bare_shot;
  EXPECT_GE(with, 0.02);
  EXPECT_GE(with, 5 * without);
}

}  // namespace
}  // namespace capsule::mission
