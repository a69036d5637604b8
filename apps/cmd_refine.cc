// capsule refine: Ipopt refinement of a plan into a trajectory (wiring of capsule::ocp).
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "capsule/maps/map_models.h"
#include "capsule/ocp/knot_profile.h"
#include "capsule/ocp/refine.h"
#include "capsule/ocp/sampling.h"
#include "capsule/planner/plan_picture.h"
#include "capsule/report/time_plot.h"
#include "command.h"

namespace capsule::apps {
namespace {

struct RefineOptions {
  RobotOptions robot;
  std::string plan_path, map_path, out_path, png_path;
  double rate_hz = 50;
  bool json = false;
};

nlohmann::json SegmentJson(const ocp::RefinedSegment& s) {
  return {{"index", s.index},           {"mode", formats::ToString(s.mode)},
          {"t0_s", s.t0_s},             {"hold_s", s.hold_s},
          {"duration_s", s.duration_s}, {"predicted_energy_j", s.predicted_energy_j},
          {"status", ocp::ToString(s.status)}, {"iterations", s.iterations},
          {"solve_time_s", s.solve_time_s}, {"variables", s.variables}, {"constraints", s.constraints}};
}

// FILE.png -> FILE_time.png
std::string TimePlotPath(const std::string& png) {
  const auto dot = png.rfind('.');
  const auto slash = png.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return png + "_time.png";
  return png.substr(0, dot) + "_time" + png.substr(dot);
}

// The trajectory over the map (the planner's plan picture of the refined path, sampled
// at 10 Hz) and the time plots of speed, thrust, tilt, pitch, power and energy at the
// knots (ocp::ProfileAtKnots).
void WritePictures(const robot::Robot& robot, const maps::GroundModel& ground, const ocp::Trajectory& t,
                   const std::string& title, const std::string& png) {
  formats::Plan picture;
  picture.status = formats::PlanStatus::kSolved;
  const std::vector<formats::Setpoint> sps = ocp::SampleSetpoints(robot, t, 10);
  for (const auto& seg : t.segments) {
    formats::PlanSegment ps;
    ps.mode = seg.mode;
    for (const auto& sp : sps) {
      if (sp.t_s >= seg.t0_s - 1e-9 && sp.t_s <= seg.t0_s + seg.duration_s + 1e-9) ps.waypoints.push_back(sp.p_WA);
    }
    if (ps.waypoints.size() < 2) continue;
    picture.segments.push_back(std::move(ps));
  }
  if (!picture.segments.empty()) {
    picture.start_W = picture.segments.front().waypoints.front();
    picture.goal_W = picture.segments.back().waypoints.back();
  }
  planner::RenderPlanPng(ground, picture, title, png);

  const ocp::KnotProfile k = ocp::ProfileAtKnots(robot, t);
  constexpr double kDeg = 180 / M_PI;
  auto series = [](const char* label, const ocp::KnotSeries& s, double scale) {
    report::Series out{label, s.t_s, {}};
    for (const double v : s.value) out.y.push_back(v * scale);
    return out;
  };
  const report::Series speed = series("|v|", k.speed_mps, 1), thrust1 = series("F_1", k.thrust1_n, 1),
                       thrust2 = series("F_2", k.thrust2_n, 1), tilt1 = series("theta_1", k.tilt1_rad, kDeg),
                       tilt2 = series("theta_2", k.tilt2_rad, kDeg), pitch = series("pitch", k.pitch_rad, kDeg),
                       watts = series("predicted P", k.power_w, 1), joules = series("predicted E", k.energy_j, 1);
  report::TimeFigure fig;
  std::string plain = title;  // gnuplot's enhanced text would subscript after '_'
  for (char& c : plain) {
    if (c == '_') c = ' ';
  }
  fig.title = plain + ": refined trajectory (knots; take-off hold at its mean power)";
  fig.panels = {{"speed (m/s)", {speed}},
                {"rotor thrust (N)", {thrust1, thrust2}},
                {"rotor tilt (deg)", {tilt1, tilt2}},
                {"body pitch (deg)", {pitch}},
                {"power (W)", {watts}},
                {"energy (J)", {joules}}};
  report::WriteTimeFigurePng(fig, TimePlotPath(png));
}

// Before any work: a setpoint period longer than a segment would leave it without a
// setpoint (the plan's durations; the trajectory's own are checked before it is
// written). A segment the plan prices at no duration (a roll shorter than a wheel turn
// before a take-off: the wheels stop where they began, planner/plan.h) is refined into a
// motion of its own duration, which that later check covers.
void CheckRateKeepsSegments(const formats::Plan& plan, double rate_hz, const std::string& origin) {
  for (std::size_t i = 0; i < plan.segments.size(); ++i) {
    const formats::PlanSegment& s = plan.segments[i];
    if (s.duration_s > 0 && s.duration_s * rate_hz < 1) {
      std::ostringstream m;
      m << "--rate " << rate_hz << " Hz keeps no setpoint in segment " << i << " (" << formats::ToString(s.mode)
        << ", " << s.duration_s << " s in " << origin << "): give at least " << 1 / s.duration_s << " Hz";
      throw CommandError(kExitBadInput, m.str());
    }
  }
}

void Run(const RefineOptions& o) {
  if (!(o.rate_hz > 0 && o.rate_hz <= 1000)) throw CommandError(kExitBadInput, "--rate must be in (0, 1000] Hz");
  const std::string time_png = o.png_path.empty() ? "" : TimePlotPath(o.png_path);
  RefuseOutputsOverInputs({{"--out", o.out_path}, {"--png", o.png_path}, {"--png (time plots)", time_png}},
                          {{"--plan", o.plan_path}, {"--map", o.map_path}, o.robot.Input()});
  const robot::Robot robot = o.robot.Load();
  const formats::Plan plan = formats::ReadPlanFile(o.plan_path);
  ocp::CheckRefinable(plan, o.plan_path);
  CheckRateKeepsSegments(plan, o.rate_hz, o.plan_path);
  const maps::LoadedMapModels map = LoadMapModelsOrFail(o.map_path, robot);
  const maps::DistanceField& field = *map.models.field;
  const maps::GroundModel& ground = map.models.ground;
  const ocp::OcpSettings settings = ocp::SettingsFromRobot(robot);
  std::ostream& human = o.json ? std::cerr : std::cout;
  human << std::fixed;
  ocp::RefineResult r = ocp::RefinePlan(robot, plan, {&field, &ground}, settings, [&human](const ocp::RefinedSegment& s) {
    human << "segment " << s.index << " " << std::left << std::setw(8) << formats::ToString(s.mode) << std::right
          << std::setprecision(2) << " T " << std::setw(6) << s.duration_s << " s  E " << std::setw(8)
          << std::setprecision(1) << s.predicted_energy_j << " J  " << ocp::ToString(s.status) << ", " << s.iterations
          << " iterations, " << std::setprecision(2) << s.solve_time_s << " s (" << s.variables << " variables, "
          << s.constraints << " constraints)\n";
  });
  if (r.failure) {
    if (o.json) {
      nlohmann::json j = {{"status", ocp::ToString(r.failure->status)},
                          {"failed_segment", r.failure->segment},
                          {"failed_mode", formats::ToString(r.failure->mode)},
                          {"binding_limit", r.failure->limit},
                          {"message", r.failure->message}};
      if (r.failure->t_s) j["failed_t_s"] = *r.failure->t_s;
      PrintJson(j);
    }
    throw CommandError(r.failure->status == ocp::SolveStatus::kInfeasible ? kExitNoSolution : kExitFailed,
                       "refinement failed: " + r.failure->message);
  }
  r.trajectory.map = o.map_path;
  formats::Trajectory sampled = ocp::ToFormatsTrajectory(robot, r.trajectory, o.rate_hz);
  formats::LabelSetpointSegments(&sampled);
  formats::CheckTrajectorySequence(sampled, "the refined trajectory");
  // A file that cannot be written ends the run with formats::OutputError (exit 1).
  if (!o.out_path.empty()) formats::WriteTrajectoryFile(sampled, o.out_path);
  if (!o.png_path.empty()) {
    try {
      WritePictures(robot, ground, r.trajectory, o.plan_path, o.png_path);
    } catch (const std::exception& e) {
      throw CommandError(kExitFailed, std::string("--png: ") + e.what());
    }
    human << "pictures: " << o.png_path << " (over the map), " << time_png << " (time plots)\n";
  }
  if (o.json) {
    nlohmann::json segs = nlohmann::json::array();
    for (const auto& s : r.trajectory.segments) segs.push_back(SegmentJson(s));
    PrintJson({{"status", "solved"},
               {"predicted_energy_j", r.trajectory.predicted_energy_j},
               {"duration_s", r.trajectory.duration_s},
               {"rate_hz", o.rate_hz},
               {"out", o.out_path},
               {"segments", segs}});
  } else {
    std::cout << "trajectory: " << std::setprecision(2) << r.trajectory.duration_s << " s, predicted energy "
              << std::setprecision(1) << r.trajectory.predicted_energy_j << " J";
    if (!o.out_path.empty()) std::cout << ", written to " << o.out_path << " (setpoints at " << o.rate_hz << " Hz)";
    std::cout << "\n";
  }
}

void AddRefineCommand(CLI::App& app) {
  auto o = std::make_shared<RefineOptions>();
  auto* cmd = app.add_subcommand("refine", "Refine a plan into a dynamically feasible trajectory (Ipopt)");
  cmd->add_option("--plan", o->plan_path, "plan.json from capsule plan")->required();
  cmd->add_option("--map", o->map_path, "The map the plan was made on (.bt or .ot)")->required();
  cmd->add_option("--out", o->out_path, "Write trajectory.json here (schema: docs/ocp.md)");
  cmd->add_option("--rate", o->rate_hz, "Setpoint stream rate, Hz (default 50)");
  cmd->add_option("--png", o->png_path,
                  "Draw the trajectory over the map into FILE and its time plots into FILE_time.png");
  cmd->add_flag("--json", o->json, "Print the summary as one JSON object");
  o->robot.AddTo(cmd);
  cmd->callback([o] { Run(*o); });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddRefineCommand, 55);
}  // namespace capsule::apps
