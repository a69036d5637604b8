// sysid benchmarks: ULog parsing throughput on the shared PX4 logs (from memory, so disk
// speed is left out), the PX4 -> LogSeries mapping, the flight-log CSV reader on a
// 10-minute 400 Hz log, and the aerial fit on a simulated 10-minute 400 Hz log (one core).
// Google Benchmark prints the table; bytes_per_second is the throughput. The shared logs
// come from $CAPSULE_SHARED_DATA/logs (skipped without it).
#include <benchmark/benchmark.h>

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

void BM_FitAerial10Min(benchmark::State& state) {
  capsule::sysid::testing::SimOptions o;
  o.duration_s = 600.0;
  const auto log = capsule::sysid::testing::Simulate(capsule::sysid::testing::Truth(), o);
  const auto prior = capsule::robot::LoadRobot("");
  for (auto _ : state) {
    auto fit = capsule::sysid::FitAerial(log, prior);
    benchmark::DoNotOptimize(fit);
    state.counters["samples"] = static_cast<double>(fit.fitted_error.samples);
  }
}

}  // namespace

int main(int argc, char** argv) {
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
  benchmark::RegisterBenchmark("FitAerial/10min_400Hz", BM_FitAerial10Min)->Unit(benchmark::kMillisecond)->Iterations(1);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
