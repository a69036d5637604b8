#include "capsule/report/time_plot.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "capsule/formats/output_file.h"

namespace capsule::report {
namespace {

// gnuplot reads strings in single quotes; a quote inside is doubled.
std::string Quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

class TempFile {
 public:
  explicit TempFile(const std::string& suffix) {
    const char* dir = std::getenv("TMPDIR");
    std::string pattern = std::string(dir && *dir ? dir : "/tmp") + "/capsule_plot_XXXXXX" + suffix;
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    const int fd = mkstemps(buf.data(), static_cast<int>(suffix.size()));
    if (fd < 0) throw PlotError("cannot create a temporary file for gnuplot");
    close(fd);
    path_ = buf.data();
  }
  ~TempFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// A PNG's last chunk is IEND: a picture cut short (full disk, file-size limit) lacks it.
bool EndsWithPngTrailer(const std::string& path) {
  static const char kIend[] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', '\xae', 'B', '\x60', '\x82'};
  std::ifstream in(path, std::ios::binary);
  if (!in.seekg(-static_cast<std::streamoff>(sizeof kIend), std::ios::end)) return false;
  char tail[sizeof kIend];
  return in.read(tail, sizeof tail) && std::equal(tail, tail + sizeof tail, kIend);
}

}  // namespace

void WriteTimeFigurePng(const TimeFigure& figure, const std::string& png_path) {
  if (figure.panels.empty()) throw PlotError("a figure needs at least one panel");
  TempFile data(".dat"), script(".gp");
  // gnuplot draws into a temporary file beside png_path; only a whole PNG replaces it.
  formats::OutputFile png(png_path, ".png");
  {
    std::ofstream out(data.path());
    out.precision(9);
    // One gnuplot data block (separated by two blank lines) per series.
    for (const Panel& panel : figure.panels) {
      for (const Series& s : panel.series) {
        if (s.t_s.size() != s.y.size()) throw PlotError("series '" + s.label + "': time and value counts differ");
        for (size_t i = 0; i < s.t_s.size(); ++i) out << s.t_s[i] << ' ' << s.y[i] << '\n';
        if (s.t_s.empty()) out << "nan nan\n";
        out << "\n\n";
      }
    }
  }
  {
    std::ofstream gp(script.path());
    const int height = figure.panel_height_px * static_cast<int>(figure.panels.size()) + 60;
    gp << "set terminal pngcairo size " << figure.width_px << "," << height << " font 'Sans,10'\n";
    gp << "set output " << Quoted(png.temp_path()) << "\n";
    gp << "set multiplot layout " << figure.panels.size() << ",1 title " << Quoted(figure.title) << "\n";
    gp << "set grid\nset key outside right top\nset lmargin 12\nset rmargin 22\n";
    int block = 0;
    for (size_t p = 0; p < figure.panels.size(); ++p) {
      const Panel& panel = figure.panels[p];
      gp << (panel.log_scale ? "set logscale y\n" : "unset logscale y\n");
      gp << "set ylabel " << Quoted(panel.y_label) << "\n";
      gp << (p + 1 == figure.panels.size() ? "set xlabel 'time (s)'\n" : "unset xlabel\n");
      gp << "plot ";
      for (size_t k = 0; k < panel.series.size(); ++k) {
        gp << (k ? ", " : "") << Quoted(data.path()) << " index " << block++ << " using 1:2 with lines lw 1.5 title "
           << Quoted(panel.series[k].label);
      }
      if (panel.series.empty()) gp << "NaN notitle";
      gp << "\n";
    }
    gp << "unset multiplot\n";
  }
  const char* env = std::getenv("CAPSULE_GNUPLOT");
  const std::string program = env && *env ? env : "gnuplot";
  const std::string command = program + " " + Quoted(script.path()) + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw PlotError("cannot start a shell to run " + program + ": " + std::strerror(errno));
  std::string output;
  char buf[256];
  while (fgets(buf, sizeof buf, pipe)) output += buf;
  const int status = pclose(pipe);
  const std::string said = output.empty() ? "" : ": " + output.substr(0, 300);
  // The shell answers 127 for a program it cannot find and 126 for one it cannot run.
  if (status == -1) throw PlotError("could not wait for " + program + ": " + std::strerror(errno));
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    throw PlotError("'" + program + "' was not found, so " + png_path +
                    " was not drawn (install Debian's gnuplot-nox, or name the program in CAPSULE_GNUPLOT)");
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 126) {
    throw PlotError("'" + program + "' cannot be run (not executable?), so " + png_path + " was not drawn" + said);
  }
  if (WIFSIGNALED(status)) {
    throw PlotError(program + " was killed by signal " + std::to_string(WTERMSIG(status)) + " drawing " + png_path + said);
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw PlotError(program + " failed drawing " + png_path + " (exit status " +
                    std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : status) + ")" + said);
  }
  if (!EndsWithPngTrailer(png.temp_path())) {
    throw PlotError(program + " ran but wrote no whole picture for " + png_path + said);
  }
  png.Commit();
}

}  // namespace capsule::report
