// `capsule mission` end to end on the shipped scenarios (one TEST each, so CTest runs
// them in parallel): exit code and --json status, every file written, and the energy
// of the plan, of the refined trajectory and of the simulation against each other.
//
// Tolerances, and the measured runs they hold (default robot, seed 1; plan / optimizer /
// simulated J; docs/mission.md has the tables):
//   incline_cliff 1,2 -> 15,2   2137 / 2273 / 2216     take-off 870/940, air 661/661,
//                               landing 453/496; flight 1984 / 2097
//   wall 5,2 -> 25,2            320.8 / 340.5 / 371.7  (rolls through the gap)
//   wall over, factor 0.04      6603 (at factor 1) / 6756 / 6704  take-off 894/965,
//                               air 5224/5269, landing 483/508
//   rough 0.5,2.2 -> 3.5,2.2    34.1 / 47.9 / 55.4     (crosses field A on wheels)
//   building 2,8 -> 10,8        4031 / 4172 / 4126     flight 3975 / 4088
//   canyon 1,8 -> 39,8          2875 / 3022 / 2969     flight 2535 / 2617
//   hills_50 5,5 -> 45,45       522 / 581 / 614        (rolls 58 m)
// - simulation vs optimizer, whole mission: |E_sim - E_pred| <= 15 % E_pred + 3 W x T
//   (the balance loop's servo work on wheels, which the optimizer's open-loop wheel
//   model does not spend: +3 to +17 % on the flying missions' wheel segments, +16 % on
//   rough);
// - plan vs optimizer, each wheel segment: within 25 % + 16 J (the 16 J a start and a
//   stop, about 3 s at the 5.25 W rolling power, which the plan does not price; measured
//   13.5 J on building's 2.2 m roll, 10.9 J on the wall over-flight's last 0.2 m);
// - plan vs optimizer, the flight segments together: within 10 % (-5 % to -2 %), and
//   each take-off, air and landing segment within 10 % on every flying mission
//   (measured -9.2 % to +3.4 %);
// - plan vs simulation, whole mission, missions with a flight: within 5 % (-3.6 %,
//   -2.3 %, -3.1 %, the wall over-flight -1.5 %);
// - the optimizer's take-off stop within 0.1 m of the plan's (planner/plan.h; measured
//   0.008 m on incline_cliff), on canyon 0.3 m (0.262 m, below);
// - the log's own energy (integral of power_w over t_s) against the summary: 1 %;
// - the last logged position within 0.3 m of the plan's goal in the plane.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "capsule/formats/plan.h"
#include "capsule/planner/cost_model.h"
#include "capsule/planner/plan.h"
#include "capsule/robot/robot_file.h"
#include "support/test_text.h"

namespace {

namespace fs = std::filesystem;
namespace formats = capsule::formats;
namespace robot = capsule::robot;
using nlohmann::json;

struct Scenario {
  std::string name, map, start, goal;
  std::vector<std::string> modes;  // the plan's segment modes
  bool pure_flight_possible, pure_rolling_possible;
  std::string settings = "";       // extra --set k=v
};

using capsule::test_support::ReadText;

// t_s, power_w and the COM's x, y of every row of the flight-log CSV.
struct LogSummary {
  long rows = 0;
  double energy_j = 0, last_x = 0, last_y = 0, last_t = 0;
  bool monotonic = true;
};
LogSummary ReadLog(const fs::path& p) {
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) head.push_back(c);
  }
  auto col = [&head](const std::string& name) {
    for (size_t i = 0; i < head.size(); ++i) {
      if (head[i] == name) return static_cast<int>(i);
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  };
  const int it = col("t_s"), ip = col("power_w"), ix = col("x_m"), iy = col("y_m");
  LogSummary s;
  bool first = true;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (cells.size() != head.size()) {
      ADD_FAILURE() << p << " row " << s.rows + 2 << ": " << cells.size() << " cells, header has " << head.size();
      break;
    }
    const double t = std::stod(cells[it]);
    if (!first) {
      if (t <= s.last_t) s.monotonic = false;
      s.energy_j += std::stod(cells[ip]) * (t - s.last_t);
    }
    first = false;
    s.last_t = t;
    s.last_x = std::stod(cells[ix]);
    s.last_y = std::stod(cells[iy]);
    ++s.rows;
  }
  return s;
}

// Runs `capsule mission --json` on the scenario into `dir`: exit 0, status completed,
// every file written, a progress line per stage.
void RunMissionCli(const Scenario& sc, const fs::path& dir, json* summary) {
  const std::string map = std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/" + sc.map + ".bt";
  const std::string cmd = std::string(CAPSULE_BINARY_DIR) + "/capsule mission --map " + map + " --start " + sc.start +
                          " --goal " + sc.goal + " " + sc.settings + " --out " + dir.string() + " --json > " +
                          (dir / "summary.json").string() + " 2> " + (dir / "progress.txt").string();
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc)) << cmd;
  ASSERT_EQ(WEXITSTATUS(rc), 0) << cmd << "\n" << ReadText(dir / "progress.txt");
  *summary = json::parse(ReadText(dir / "summary.json"));
  EXPECT_EQ((*summary)["status"], "completed");
  for (const char* f : {"plan.json", "plan.png", "trajectory.json", "simulation.csv", "time_plots.png",
                        "tracking_error.png", "report.html"}) {
    EXPECT_TRUE(fs::exists(dir / f) && fs::file_size(dir / f) > 0) << f;
  }
  // Progress: one line per stage at least.
  const std::string progress = ReadText(dir / "progress.txt");
  for (const char* stage : {"plan:", "refine:", "simulate:", "report:"}) {
    EXPECT_NE(progress.find(stage), std::string::npos) << stage;
  }
}

// plan.json: solved, the scenario's modes, its energy the summary's, the comparisons.
void CheckPlan(const Scenario& sc, const json& j, const json& plan) {
  EXPECT_EQ(plan["status"], "solved");
  ASSERT_EQ(plan["segments"].size(), sc.modes.size());
  for (size_t i = 0; i < sc.modes.size(); ++i) EXPECT_EQ(plan["segments"][i]["mode"], sc.modes[i]) << i;
  const double plan_j = plan["total"]["energy_j"];
  EXPECT_NEAR(plan_j, j["plan"]["total"]["energy_j"].get<double>(), 1e-6 * plan_j);
  EXPECT_EQ(!j["pure_flight"].is_null(), sc.pure_flight_possible);
  EXPECT_EQ(!j["pure_rolling"].is_null(), sc.pure_rolling_possible);
  if (sc.pure_flight_possible) {
    EXPECT_GE(j["pure_flight"]["energy_j"].get<double>(), plan_j - 1e-9);  // the plan may be the pure flight
    EXPECT_NEAR(j["mission_efficiency_plan"].get<double>(), 1 - plan_j / j["pure_flight"]["energy_j"].get<double>(), 1e-9);
  }
}

// The plan's wheel and flight energies and the optimizer's prediction of the flights.
struct SegmentEnergies {
  double wheel_plan = 0, flight_plan = 0, flight_pred = 0;
};

// trajectory.json: every segment solved, one per plan segment, same modes; each wheel
// segment's prediction near the plan's, the flights' together within their band.
void CheckTrajectory(const json& plan, const json& traj, SegmentEnergies* e, bool physical_plan) {
  EXPECT_EQ(traj["status"], "solved");
  ASSERT_EQ(traj["segments"].size(), plan["segments"].size());
  for (size_t i = 0; i < traj["segments"].size(); ++i) {
    const json& s = traj["segments"][i];
    EXPECT_EQ(s["mode"], plan["segments"][i]["mode"]) << i;
    const std::string status = s["solver"]["status"];
    EXPECT_TRUE(status == "solved" || status == "solved_acceptable") << i << ": " << status;
    const double planned = plan["segments"][i]["energy_j"], predicted = s["predicted_energy_j"];
    if (s["mode"] == "wheel") {
      e->wheel_plan += planned;
      EXPECT_NEAR(predicted, planned, 0.25 * planned + 16.0) << "wheel segment " << i;
    } else {
      e->flight_plan += planned;
      e->flight_pred += predicted;
    }
  }
  if (e->flight_plan > 0 && physical_plan) {
    EXPECT_NEAR(e->flight_plan, e->flight_pred, 0.10 * e->flight_pred) << "flight segments";
  }
}

// The simulation and its log against the optimizer's prediction and the plan's goal.
LogSummary CheckSimulation(const json& sim, const json& plan, const json& traj, const fs::path& log_path) {
  const double pred_j = traj["predicted_energy_j"], pred_t = traj["duration_s"];
  EXPECT_TRUE(sim["completed"].get<bool>());
  EXPECT_FALSE(sim["crashed"].get<bool>());
  const double sim_j = sim["energy_j"];
  // The tracking-error plot's largest counted error bounds both RMSEs (the same samples:
  // its follower beside the flight keeps the flight's clock).
  const double max_err = sim["position_error_max_m"];
  EXPECT_GE(max_err + 1e-9, sim["position_rmse_m"]["air"].get<double>());
  EXPECT_GE(max_err + 1e-9, sim["position_rmse_m"]["wheel"].get<double>());
  EXPECT_LT(max_err, 1.0);
  // The tracking criterion of a refined trajectory flown with the full model and the
  // estimator in the loop (docs/control.md): 0.10 m RMS in the air, 0.05 m on wheels.
  EXPECT_LT(sim["position_rmse_m"]["air"].get<double>(), 0.10);
  EXPECT_LT(sim["position_rmse_m"]["wheel"].get<double>(), 0.05);
  EXPECT_NEAR(sim_j, pred_j, 0.15 * pred_j + 3.0 * pred_t) << "simulated vs the optimizer's prediction";
  const LogSummary log = ReadLog(log_path);
  EXPECT_GT(log.rows, 100);
  EXPECT_TRUE(log.monotonic);
  EXPECT_NEAR(log.energy_j, sim_j, 0.01 * sim_j) << "the log's energy against the summary";
  double modes_j = 0;
  for (const auto& [mode, m] : sim["modes"].items()) modes_j += m["energy_j"].get<double>();
  EXPECT_NEAR(modes_j, sim_j, 0.01 * sim_j) << "energy by mode adds up";
  const double gx = plan["goal"][0], gy = plan["goal"][1];
  EXPECT_LE(std::hypot(log.last_x - gx, log.last_y - gy), 0.3) << "ends at the goal";
  return log;
}

// The report names the outcome and embeds its three figures.
void CheckReport(const fs::path& report) {
  const std::string html = ReadText(report);
  EXPECT_NE(html.find("completed"), std::string::npos);
  size_t images = 0;
  for (size_t at = html.find("src=\"data:image/png;base64,"); at != std::string::npos;
       at = html.find("src=\"data:image/png;base64,", at + 1)) {
    ++images;
  }
  EXPECT_EQ(images, 3u);
}

// The plan's segment energies as the physics prices them: plan.json's own, or, for a
// plan made with a calibration factor (planning.air_power_factor != 1), its waypoints
// priced again with the default robot file (factor 1), which the optimizer and the
// simulator fly with.
std::vector<double> PhysicalPlanEnergies(const Scenario& sc, const fs::path& plan_path) {
  formats::Plan plan = formats::ReadPlanFile(plan_path.string());
  if (!sc.settings.empty()) capsule::planner::PriceSegments(capsule::planner::CostModel(robot::LoadRobot("")), &plan);
  std::vector<double> e;
  for (const auto& s : plan.segments) e.push_back(s.energy_j);
  return e;
}

// Each flight segment of the plan against the optimizer's: within 10 % (header).
void CheckFlightSegments(const std::vector<double>& plan_j, const json& plan, const json& traj) {
  for (size_t i = 0; i < plan["segments"].size(); ++i) {
    const std::string mode = plan["segments"][i]["mode"];
    if (mode == "wheel") continue;
    const double predicted = traj["segments"][i]["predicted_energy_j"];
    EXPECT_NEAR(plan_j[i], predicted, 0.10 * predicted) << mode << " segment " << i;
  }
}

// The optimizer's wheel segment before a take-off ends within 0.1 m of the plan's
// take-off stop (planner/plan.h: a whole number of wheel turns from where it began; the
// plan measures the surface from the voxel heights, the optimizer rolls on the ground's
// plane-fit slopes: 0.008 m apart on incline_cliff).
void CheckTakeoffStops(const fs::path& plan_path, const json& traj, double band_m) {
  const formats::Plan plan = formats::ReadPlanFile(plan_path.string());
  for (size_t i = 0; i + 1 < plan.segments.size(); ++i) {
    if (plan.segments[i].mode != formats::Mode::kWheel || plan.segments[i + 1].mode != formats::Mode::kTakeoff) continue;
    const auto stop = capsule::planner::TakeoffStopOf(plan.segments[i].waypoints, 0.14);
    const json& end = traj["segments"][i]["knots"].back()["state"]["axle_xy_m"];
    const double dx = end[0].get<double>() - stop.wheel_waypoints.back().x();
    const double dy = end[1].get<double>() - stop.wheel_waypoints.back().y();
    EXPECT_LT(std::hypot(dx, dy), band_m) << "take-off stop of wheel segment " << i;
  }
}

// Bands of the flight checks (header): the whole plan against the simulation, the
// take-off stop against the optimizer's.
struct Bands {
  double plan_vs_sim = 0.05, stop_m = 0.10;
};

// The energies of the plan (priced by the physics), the optimizer and the simulation
// against each other: wheel segments and flights (CheckTrajectory), each flight segment,
// and the whole mission against the simulation (header).
void CheckEnergies(const Scenario& sc, const fs::path& dir, const json& plan, const json& traj, const json& sim,
                   const SegmentEnergies& e, const Bands& bands) {
  const std::vector<double> plan_j = PhysicalPlanEnergies(sc, dir / "plan.json");
  double total_j = 0;
  for (double x : plan_j) total_j += x;
  const double sim_j = sim["energy_j"];
  if (e.flight_plan > 0) {
    EXPECT_NEAR(total_j, sim_j, bands.plan_vs_sim * sim_j) << "plan vs simulation, whole mission";
    CheckFlightSegments(plan_j, plan, traj);
    CheckTakeoffStops(dir / "plan.json", traj, bands.stop_m);
  }
  std::printf("%s: plan %.1f J priced by the physics, simulated %.1f J (%+.1f %%)\n", sc.name.c_str(), total_j, sim_j,
              100 * (total_j / sim_j - 1));
  for (size_t i = 0; i < plan_j.size(); ++i) {
    const double pred = traj["segments"][i]["predicted_energy_j"], simulated = sim["segments"][i]["energy_j"];
    std::printf("  %zu %-8s plan %7.1f optimizer %7.1f (%+5.1f %%) simulated %7.1f (%+5.1f %%)\n", i,
                plan["segments"][i]["mode"].get<std::string>().c_str(), plan_j[i], pred, 100 * (plan_j[i] / pred - 1),
                simulated, 100 * (plan_j[i] / simulated - 1));
  }
}

void RunAndCheck(const Scenario& sc, Bands bands = {}) {
  const fs::path dir = fs::path(CAPSULE_BINARY_DIR) / "tests" / "mission" / ("out_" + sc.name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  json j;
  RunMissionCli(sc, dir, &j);
  if (::testing::Test::HasFatalFailure()) return;
  const json plan = json::parse(ReadText(dir / "plan.json"));
  CheckPlan(sc, j, plan);
  if (::testing::Test::HasFatalFailure()) return;
  const json traj = json::parse(ReadText(dir / "trajectory.json"));
  SegmentEnergies e;
  CheckTrajectory(plan, traj, &e, sc.settings.empty());
  if (::testing::Test::HasFatalFailure()) return;
  const LogSummary log = CheckSimulation(j["simulation"], plan, traj, dir / "simulation.csv");
  CheckReport(dir / "report.html");
  CheckEnergies(sc, dir, plan, traj, j["simulation"], e, bands);
  const double plan_j = plan["total"]["energy_j"], pred_j = traj["predicted_energy_j"];
  std::printf("%s: plan %.1f J (wheel %.1f, flight %.1f), optimizer %.1f J (flight %.1f), simulated %.1f J, log %.1f J\n",
              sc.name.c_str(), plan_j, e.wheel_plan, e.flight_plan, pred_j, e.flight_pred,
              j["simulation"]["energy_j"].get<double>(), log.energy_j);
}

TEST(MissionCli, InclineCliff) {
  RunAndCheck({"incline_cliff", "incline_cliff", "1,2", "15,2", {"wheel", "takeoff", "air", "landing", "wheel"}, true, false});
}

// Rolls the 37 m round through the gap: flying over never pays with the default powers.
TEST(MissionCli, Wall) { RunAndCheck({"wall", "wall", "5,2", "25,2", {"wheel"}, true, true}); }

// Across field A (2-3 cm tiles) on wheels; the 0.6 m ceiling leaves no room to fly.
TEST(MissionCli, Rough) { RunAndCheck({"rough", "rough", "0.5,2.2", "3.5,2.2", {"wheel"}, false, true}); }

// (10, 8) without z is the highest surface there, the roof at z 6.3: rolls to the west
// wall, flies up it onto the roof and rolls on; no rolling path reaches the roof.
TEST(MissionCli, Building) {
  RunAndCheck({"building", "building", "2,8", "10,8", {"wheel", "takeoff", "air", "landing", "wheel"}, true, false});
}

// Along the canyon floor, a hop over the obstacle near x 19, on along the floor. The
// take-off stop within 0.3 m of the plan's (measured 0.262 m: the plan's roll zig-zags
// from cell to cell over its 19 m, and the optimizer rolls a smoother, shorter line
// within its corridor, so its turns end further on).
TEST(MissionCli, Canyon) {
  Bands bands;
  bands.stop_m = 0.3;
  RunAndCheck({"canyon", "canyon", "1,8", "39,8", {"wheel", "takeoff", "air", "landing", "wheel"}, true, false}, bands);
}

// Over the wall with flight priced at 4 % (planning.air_power_factor 0.04): the plan
// rolls 0.2 m to its take-off stop (less than a turn: priced as no roll, the take-off at
// the start), flies over, lands and rolls 0.2 m to the goal. The comparisons use its
// waypoints priced by the physics (factor 1).
TEST(MissionCli, WallOverFlight) {
  RunAndCheck({"wall_over", "wall", "5,2", "25,2", {"wheel", "takeoff", "air", "landing", "wheel"}, true, true,
               "--set planning.air_power_factor=0.04"});
}

// 58 m across the 50 m hills on wheels (flying would cost 47 x more).
TEST(MissionCli, Hills50) { RunAndCheck({"hills_50", "hills_50", "5,5", "45,45", {"wheel"}, true, true}); }

TEST(MissionCli, BadInputExitCodes) {
  const std::string capsule = std::string(CAPSULE_BINARY_DIR) + "/capsule";
  const std::string map = std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/incline_cliff.bt";
  const std::string out = (fs::path(CAPSULE_BINARY_DIR) / "tests" / "mission" / "out_bad").string();
  auto code = [](const std::string& cmd) {
    const int rc = std::system((cmd + " > /dev/null 2>&1").c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  EXPECT_EQ(code(capsule + " mission --map /nonexistent.bt --start 1,2 --goal 3,2 --out " + out), 2);
  EXPECT_EQ(code(capsule + " mission --map " + map + " --start 40,2 --goal 15,2 --out " + out), 2);
  EXPECT_EQ(code(capsule + " mission --map " + map + " --start 1,x --goal 15,2 --out " + out), 2);
  EXPECT_EQ(code(capsule + " mission --map " + map + " --out " + out), 2);
  EXPECT_EQ(code(capsule + " mission --start 1,2 --goal 15,2 --out " + out), 2);
  EXPECT_EQ(code(capsule + " mission --map " + map + " --start 1,2 --goal 15,2 --out /dev/null/x"), 2);
}

}  // namespace
