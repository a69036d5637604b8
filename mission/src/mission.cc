#include "capsule/mission/mission.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "capsule/control/simulator.h"
#include "capsule/formats/arrival.h"
#include "capsule/formats/output_file.h"
#include "capsule/maps/map_file.h"
#include "capsule/planner/charge.h"
#include "capsule/maps/map_models.h"
#include "capsule/mission/report.h"
#include "capsule/mission/sim_adapters.h"
#include "capsule/mission/sim_figures.h"
#include "capsule/ocp/sampling.h"
#include "capsule/planner/plan.h"
#include "capsule/planner/plan_picture.h"
#include "capsule/report/time_plot.h"
#include "text.h"

namespace capsule::mission {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string ModeList(const formats::Plan& plan) {
  std::string s;
  for (const auto& seg : plan.segments) s += (s.empty() ? "" : " ") + std::string(formats::ToString(seg.mode));
  return s;
}

// What the stages share: the outcome they fill in, the folder they write to and the
// progress lines. A stage returns false when the mission stops there (its status and
// message set by Fail).
struct Pipeline {
  const robot::Robot& robot;
  const MissionConfig& config;
  const MissionProgress& progress;
  MissionOutcome& out;
  std::filesystem::path dir;

  void Say(const std::string& line) const {
    if (progress) progress(line);
  }
  std::string InDir(const char* name) const { return (dir / name).string(); }
  bool Fail(MissionStatus status, const std::string& message) {
    out.status = status;
    out.message = message;
    return false;
  }
};

// The planner on the mission's map (it holds the conditioned map's models).
struct PlannedOn {
  std::unique_ptr<planner::MissionPlanner> planner;
};

// The setpoint rate and the output folder (created when missing).
bool CheckConfig(Pipeline& p) {
  if (!(p.config.rate_hz > 0 && p.config.rate_hz <= 1000)) {
    return p.Fail(MissionStatus::kBadInput, "setpoint rate must be in (0, 1000] Hz");
  }
  std::error_code ec;
  std::filesystem::create_directories(p.dir, ec);
  if (ec || !std::filesystem::is_directory(p.dir)) {
    return p.Fail(MissionStatus::kBadInput,
                  "output folder '" + p.dir.string() + "': " + (ec ? ec.message() : std::string("not a folder")));
  }
  return true;
}

// The same search on wheels alone, for the summary's comparison: the planner's own when
// it searched it (a lattice plan that flies), else searched here.
void ComparePureRolling(Pipeline& p, const planner::MissionPlanner& mp, const planner::MissionRequest& req) {
  p.out.pure_rolling_checked = true;
  if (p.out.plan->pure_roll_searched) {
    p.out.pure_rolling = p.out.plan->pure_roll_total;
  } else {
    planner::MissionRequest rolling = req;
    rolling.lattice.fly = false;
    rolling.compare_pure_flight = false;
    const planner::MissionResult r = mp.Run(rolling);
    if (r.plan.status == formats::PlanStatus::kSolved) p.out.pure_rolling = r.plan.total;
  }
  p.Say(std::string("plan: pure rolling ") +
        (p.out.pure_rolling ? Fixed(p.out.pure_rolling->energy_j, 1) + " J" : std::string("not possible")) +
        ", pure flight " +
        (p.out.plan->pure_flight_total ? Fixed(p.out.plan->pure_flight_total->energy_j, 1) + " J"
                                       : std::string("not possible")));
}

// Fails the mission (status battery) when the plan needs more than the battery's usable
// energy: how much is missing and where the charge reaches the reserve.
bool CheckBattery(Pipeline& p) {
  const formats::Plan& plan = p.out.plan->plan;
  if (!plan.battery || !(plan.battery->missing_energy_j > 0)) return true;
  const planner::PlanCharge c = planner::ChargeAlongPlan(p.robot.battery, plan.segments);
  std::string where;
  if (c.reserve_reached) {
    const auto& r = *c.reserve_reached;
    where = "; the charge reaches the " + Fixed(100 * c.reserve_fraction, 0) + " % reserve in segment " +
            std::to_string(r.segment) + " (" + formats::ToString(plan.segments[r.segment].mode) + ") near (" +
            Fixed(r.p_W.x(), 2) + ", " + Fixed(r.p_W.y(), 2) + ", " + Fixed(r.p_W.z(), 2) + ") m, " +
            Fixed(r.time_s, 1) + " s into the mission";
  }
  return p.Fail(MissionStatus::kBattery, "the plan needs " + Fixed(plan.total.energy_j, 1) + " J but the battery holds " +
                                             Fixed(c.usable_energy_j, 1) + " J above its reserve: " +
                                             Fixed(c.missing_energy_j, 1) + " J missing" + where);
}

// Loads the map, plans (and the pure rolling beside it), writes plan.json and plan.png.
bool PlanStage(Pipeline& p, PlannedOn* on) {
  const auto t0 = Clock::now();
  planner::MissionRequest req;
  req.start = p.config.start;
  req.goal = p.config.goal;
  req.planner = p.config.planner;
  req.time_limit_s = p.config.planner_time_limit_s;
  try {
    on->planner = std::make_unique<planner::MissionPlanner>(
        maps::LoadMapModels(p.config.map_path, maps::FromRobot(p.robot)).models, p.robot, p.config.map_path);
    req.lattice.air_stride = planner::DefaultAirStride(on->planner->ground().resolution_m());
    p.Say("plan: " + p.config.planner + " planner on " + p.config.map_path + ", " + Coords(p.config.start) + " -> " +
          Coords(p.config.goal));
    p.out.plan = on->planner->Run(req);
  } catch (const InputError& e) {
    return p.Fail(MissionStatus::kBadInput, e.what());
  }
  if (p.out.plan->plan.status != formats::PlanStatus::kSolved) {
    p.out.stages.push_back({"plan", Since(t0)});
    return p.Fail(MissionStatus::kNoPath, "no path from start to goal: " + p.out.plan->tried);
  }
  const formats::Plan& plan = p.out.plan->plan;
  for (const auto& s : plan.segments) p.out.plan_segment_energy_j.push_back(s.energy_j);
  p.Say("plan: " + std::to_string(plan.segments.size()) + " segments (" + ModeList(plan) + "), " +
        Fixed(plan.total.energy_j, 1) + " J, " + Fixed(plan.total.duration_s, 1) + " s, " +
        Fixed(plan.total.length_m, 2) + " m, planned in " + Fixed(plan.planning_time_s, 2) + " s");
  if (p.config.compare_pure_rolling) ComparePureRolling(p, *on->planner, req);
  try {
    formats::WritePlanFile(plan, p.InDir("plan.json"));
    p.out.files.plan_json = p.InDir("plan.json");
  } catch (const formats::OutputError& e) {
    return p.Fail(MissionStatus::kWriteFailed, e.what());
  }
  try {
    planner::RenderPlanPng(on->planner->ground(), plan, "plan on " + p.config.map_path, p.InDir("plan.png"));
    p.out.files.plan_png = p.InDir("plan.png");
  } catch (const std::runtime_error& e) {
    p.Say(std::string("plan: picture not drawn: ") + e.what());
  }
  p.out.stages.push_back({"plan", Since(t0)});
  return CheckBattery(p);
}

// Refines the plan with Ipopt and writes trajectory.json.
bool RefineStage(Pipeline& p, const planner::MissionPlanner& mp) {
  const auto t0 = Clock::now();
  const formats::Plan& plan = p.out.plan->plan;
  try {
    ocp::CheckRefinable(plan, p.out.files.plan_json);
  } catch (const ocp::PlanInputError& e) {
    return p.Fail(MissionStatus::kRefineFailed, e.what());
  }
  p.Say("refine: " + std::to_string(plan.segments.size()) + " segments with Ipopt");
  p.out.refine = ocp::RefinePlan(p.robot, plan, {&mp.field(), &mp.ground()}, ocp::SettingsFromRobot(p.robot),
                                 [&p](const ocp::RefinedSegment& s) {
                                   p.Say("refine: segment " + std::to_string(s.index) + " " +
                                         formats::ToString(s.mode) + ": " + Fixed(s.duration_s, 2) + " s, " +
                                         Fixed(s.predicted_energy_j, 1) + " J, " + ocp::ToString(s.status) +
                                         " in " + std::to_string(s.iterations) + " iterations, " +
                                         Fixed(s.solve_time_s, 2) + " s");
                                 });
  p.out.stages.push_back({"refine", Since(t0)});
  if (p.out.refine->failure) {
    const bool infeasible = p.out.refine->failure->status == ocp::SolveStatus::kInfeasible;
    return p.Fail(infeasible ? MissionStatus::kPlanInfeasible : MissionStatus::kRefineFailed,
                  "refinement failed: " + p.out.refine->failure->message);
  }
  p.out.refine->trajectory.map = p.config.map_path;
  const formats::Trajectory& trajectory =
      p.out.trajectory.emplace(ocp::ToFormatsTrajectory(p.robot, p.out.refine->trajectory, p.config.rate_hz));
  try {
    formats::WriteTrajectoryFile(trajectory, p.InDir("trajectory.json"));
  } catch (const formats::OutputError& e) {
    return p.Fail(MissionStatus::kWriteFailed, e.what());
  }
  p.out.files.trajectory_json = p.InDir("trajectory.json");
  p.Say("refine: " + Fixed(p.out.refine->trajectory.duration_s, 2) + " s, predicted " +
        Fixed(p.out.refine->trajectory.predicted_energy_j, 1) + " J, written to " + p.out.files.trajectory_json);
  return true;
}

// Flies the setpoints trajectory.json holds (what a vehicle would get) in the closed
// loop on the map's ground; logs simulation.csv and records the figures.
bool SimulateStage(Pipeline& p, const maps::GroundModel& ground, SimFigureRecorder* figures,
                   TrackingRecorder* tracking) {
  const auto t0 = Clock::now();
  const formats::Trajectory& trajectory = *p.out.trajectory;
  const std::vector<formats::Setpoint>& setpoints = trajectory.setpoints;
  std::unique_ptr<control::CsvLogWriter> writer;
  try {
    writer = std::make_unique<control::CsvLogWriter>(p.InDir("simulation.csv"));
  } catch (const formats::OutputError& e) {
    return p.Fail(MissionStatus::kWriteFailed, e.what());
  }
  p.Say("simulate: " + std::to_string(setpoints.size()) + " setpoints in the closed loop (400 Hz onboard controllers)");
  double last_t = 0;
  bool first = true;
  const MapTerrain terrain(ground);
  try {
    p.out.run = control::FlyTrajectory(p.robot, terrain, setpoints, static_cast<int>(trajectory.segments.size()),
                                       p.config.seed, [&](const control::LogRow& row) {
                                         writer->Write(row);
                                         figures->Add(row);
                                         tracking->Add(row);
                                         auto& m = p.out.sim_modes[static_cast<int>(row.mode)];
                                         const double dt = first ? 0.0 : row.t_s - last_t;
                                         m.time_s += dt;
                                         m.energy_j += row.power_w * dt;
                                         last_t = row.t_s;
                                         first = false;
                                       });
    writer->Commit();
    p.out.files.log_csv = p.InDir("simulation.csv");
  } catch (const formats::OutputError& e) {
    return p.Fail(MissionStatus::kWriteFailed, e.what());
  }
  p.out.stages.push_back({"simulate", Since(t0)});
  // Against the plan's goal, not the last setpoint: a trajectory that ends short of the
  // plan is a mission that stopped short too.
  p.out.arrival = formats::ArrivalOf(p.out.run->final_p_WA, p.out.plan->plan.goal_W,
                                     formats::ArrivalToleranceM(ground.resolution_m()));
  p.Say("simulate: " + Fixed(p.out.run->duration_s, 1) + " s flown, " + Fixed(p.out.run->energy_j, 1) + " J" +
        (p.out.run->crashed ? ", CRASHED" : "") + (p.out.run->completed ? "" : ", did not complete"));
  return true;
}

// The flight's status, its figures, and (when asked) the pictures and report.html; also
// for a failed flight: the report shows what went wrong.
void ReportStage(Pipeline& p, const SimFigureRecorder& figures, const TrackingRecorder& tracking) {
  const auto t0 = Clock::now();
  MissionOutcome& out = p.out;
  out.time_figure = figures.Figure("closed-loop flight of the refined trajectory (" + p.robot.name + ")");
  out.tracking_figure = tracking.Figure("tracking error of the closed-loop flight (" + p.robot.name + ")");
  out.tracking_max_m = tracking.max_error_m();
  out.status = MissionStatus::kCompleted;
  if (out.run->crashed || !out.run->completed) {
    out.status = MissionStatus::kSimulationFailed;
    out.message = out.run->crashed ? "the simulated robot crashed" : "the simulated flight did not reach the end";
  } else if (!out.arrival->reached) {
    out.status = MissionStatus::kStoppedShort;
    out.message = "the simulated robot " + out.arrival->Text();
  }
  if (!p.config.write_report) return;
  try {
    report::WriteTimeFigurePng(*out.time_figure, p.InDir("time_plots.png"));
    out.files.time_plots_png = p.InDir("time_plots.png");
    report::TimeFigure tf_small = *out.tracking_figure;
    tf_small.panel_height_px = 200;
    report::WriteTimeFigurePng(tf_small, p.InDir("tracking_error.png"));
    out.files.tracking_png = p.InDir("tracking_error.png");
  } catch (const std::runtime_error& e) {  // report::PlotError, formats::OutputError
    out.stages.push_back({"report", Since(t0)});
    p.Fail(MissionStatus::kReportFailed, e.what());
    return;
  }
  out.files.report_html = p.InDir("report.html");
  out.stages.push_back({"report", Since(t0)});
  try {
    WriteReportHtml(out, out.files.report_html);
  } catch (const std::runtime_error& e) {
    out.files.report_html.clear();
    p.Fail(MissionStatus::kReportFailed, e.what());
    return;
  }
  p.Say("report: " + out.files.report_html);
}

}  // namespace

MissionOutcome RunMission(const robot::Robot& robot, const MissionConfig& config, const MissionProgress& progress) {
  MissionOutcome out;
  out.config = config;
  out.robot_name = robot.name;
  Pipeline p{robot, config, progress, out, std::filesystem::path(config.out_dir.empty() ? "." : config.out_dir)};
  PlannedOn on;
  if (!CheckConfig(p) || !PlanStage(p, &on) || !RefineStage(p, *on.planner)) return out;
  SimFigureRecorder figures;
  TrackingRecorder tracking(robot, out.trajectory->setpoints);
  if (!SimulateStage(p, on.planner->ground(), &figures, &tracking)) return out;
  ReportStage(p, figures, tracking);
  return out;
}

}  // namespace capsule::mission
