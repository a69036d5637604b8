// sysid benchmarks: ULog parsing throughput on the shared PX4 logs (from memory, so disk
// speed is left out), the PX4 -> LogSeries mapping, the flight-log CSV reader on a
// 10-minute 400 Hz log, and the aerial fit on a simulated 10-minute 400 Hz log (one core).
// Google Benchmark prints the table; bytes_per_second is the throughput. The shared logs
// come from $CAPSULE_SHARED_DATA/logs (skipped without it).
//
// `--summary FILE` appends the headline figures to FILE, one tab-separated row each
// (area, quantity, value, unit, target): MB/s per shared log (bytes over CPU time) and
// the fit time of the 10-minute log (CPU seconds, one thread; target < 5 s).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "capsule/sysid/aerial_fit.h"
#include "capsule/sysid/flight_csv.h"
#include "capsule/sysid/px4_log_series.h"
#include "capsule/sysid/ulog.h"
#include "simulated_log.h"

namespace {

std::vector<std::uint8_t> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void BM_ParseUlog(benchmark::State& state, std::vector<std::uint8_t> bytes) {
  for (auto _ : state) {
    auto log = capsule::sysid::ParseUlog(bytes.data(), bytes.size(), "bench");
    benchmark::DoNotOptimize(log);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(bytes.size()));
}

void BM_UlogToLogSeries(benchmark::State& state, std::vector<std::uint8_t> bytes) {
  const auto log = capsule::sysid::ParseUlog(bytes.data(), bytes.size(), "bench");
  for (auto _ : state) {
    auto series = capsule::sysid::LogSeriesFromUlog(log);
    benchmark::DoNotOptimize(series);
  }
}

// A 10-minute log at 400 Hz in the documented schema (240 000 rows).
std::string TenMinuteCsv() {
  std::ostringstream os;
  const auto& cols = capsule::sysid::FlightCsvColumns();
  for (std::size_t i = 0; i < cols.size(); ++i) os << (i ? "," : "") << cols[i];
  os << "\n";
  for (int r = 0; r < 240000; ++r) {
    const double t = r / 400.0;
    os << t << ",air," << 0.01 * std::sin(t) << ",-0.02,0.1,0.1,0.2,9.81," << std::cos(0.05 * t) << ",0,0,"
       << std::sin(0.05 * t) << ",1,2,1.2,0,0,0,0.45,0.46,8.8,8.9,0.1,-0.1,0.1,-0.1,0,0,0,0,15.9,30,477\n";
  }
  return os.str();
}

void BM_ParseFlightCsv(benchmark::State& state) {
  const std::string text = TenMinuteCsv();
  for (auto _ : state) {
    auto csv = capsule::sysid::ParseFlightCsv(text, "bench.csv");
    benchmark::DoNotOptimize(csv);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(text.size()));
  state.counters["rows"] = 240000;
}

// rotor_drag: a bi-copter with rotor drag (c_rd 0.2 N s/m, c_rm 0.01 N m s/m, the
// navigation estimate logged with the IMU's sample, as aerial_fit_test's) fitted with the
// rotor-drag coefficients among the unknowns (--rotor-drag).
void BM_FitAerial10Min(benchmark::State& state, bool rotor_drag) {
  capsule::sysid::testing::SimOptions o;
  o.duration_s = 600.0;
  auto truth = capsule::sysid::testing::Truth();
  if (rotor_drag) {
    truth.rotors.rotor_drag_n_s_m = 0.2;
    truth.rotors.rotor_drag_moment_n_s = 0.01;
    o.navigation_with_imu = true;
  }
  const auto log = capsule::sysid::testing::Simulate(truth, o);
  const auto prior = capsule::sysid::testing::RigidBody(capsule::robot::LoadRobot(""));
  capsule::sysid::AerialFitOptions options;
  options.fit_rotor_drag = rotor_drag;
  for (auto _ : state) {
    auto fit = capsule::sysid::FitAerial(log, prior, options);
    benchmark::DoNotOptimize(fit);
    state.counters["samples"] = static_cast<double>(fit.fitted_error.samples);
  }
}

}  // namespace

// Keeps each run's CPU time and throughput for the summary rows, printing as usual.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  SummaryReporter() : ConsoleReporter(isatty(STDOUT_FILENO) ? OO_ColorTabular : OO_Tabular) {}
  struct Row {
    std::string name;
    double cpu_s = 0;
    double bytes_per_s = 0;
  };
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      Row row;
      row.name = r.benchmark_name();
      row.cpu_s = r.GetAdjustedCPUTime() / benchmark::GetTimeUnitMultiplier(r.time_unit);
      const auto it = r.counters.find("bytes_per_second");
      if (it != r.counters.end()) row.bytes_per_s = it->second;
      rows.push_back(row);
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::vector<Row> rows;
};

int main(int argc, char** argv) {
  std::string summary_path;
  {
    int out = 1;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "--summary" && i + 1 < argc) {
        summary_path = argv[++i];
      } else if (arg.rfind("--summary=", 0) == 0) {
        summary_path = arg.substr(10);
      } else {
        argv[out++] = argv[i];
      }
    }
    argc = out;
  }
  const char* dir = std::getenv("CAPSULE_SHARED_DATA");
  const std::vector<std::string> names = {"px4_bench_disarmed.ulg", "px4_sitl_tagged_defaults.ulg",
                                          "px4_vtol_short.ulg", "px4_f450_hops.ulg"};
  if (dir == nullptr) {
    std::cerr << "sysid_bench: CAPSULE_SHARED_DATA unset; ULog benchmarks skipped\n";
  } else {
    for (const auto& n : names) {
      const std::string path = std::string(dir) + "/logs/" + n;
      if (!std::filesystem::exists(path)) {
        std::cerr << "sysid_bench: " << path << " missing; skipped\n";
        continue;
      }
      const auto bytes = ReadBytes(path);
      benchmark::RegisterBenchmark(("ParseUlog/" + n).c_str(), BM_ParseUlog, bytes)->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("UlogToLogSeries/" + n).c_str(), BM_UlogToLogSeries, bytes)
          ->Unit(benchmark::kMillisecond);
    }
  }
  benchmark::RegisterBenchmark("ParseFlightCsv/10min_400Hz", BM_ParseFlightCsv)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("FitAerial/10min_400Hz", BM_FitAerial10Min, false)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(1);
  benchmark::RegisterBenchmark("FitAerial/10min_400Hz_rotor_drag", BM_FitAerial10Min, true)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(1);
  benchmark::Initialize(&argc, argv);
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  if (!summary_path.empty()) {
    std::ofstream out(summary_path, std::ios::app);
    if (!out) {
      std::cerr << "sysid_bench: cannot append to " << summary_path << "\n";
      return 1;
    }
    for (const auto& row : reporter.rows) {
      if (row.name.rfind("ParseUlog/", 0) == 0) {
        out << "sysid\tULog parsing " << row.name.substr(10) << "\t" << row.bytes_per_s / 1e6 << "\tMB/s\t-\n";
      } else if (row.name.rfind("FitAerial/10min_400Hz_rotor_drag", 0) == 0) {  // google benchmark appends "/iterations:1"
        out << "sysid\tthe same fit with the rotor drag, one thread (CPU)\t" << row.cpu_s << "\ts\t< 5\n";
      } else if (row.name.rfind("FitAerial/10min_400Hz/", 0) == 0) {
        out << "sysid\tfit of a 10-min 400 Hz log, one thread (CPU)\t" << row.cpu_s << "\ts\t< 5\n";
      }
    }
  }
  return 0;
}
