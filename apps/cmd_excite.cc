// capsule excite: the identification flight (sysid/excitation.h) as a trajectory.json.
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "capsule/formats/trajectory.h"
#include "capsule/sysid/excitation.h"
#include "command.h"

namespace capsule::apps {
namespace {

struct ExciteOptions {
  RobotOptions robot;
  std::string out_path;
  std::string box = "0:4,0:4,0:2.5";
  double duration_s = 60;
  unsigned seed = 1;
  std::string unknown;
  std::string map_path;
  bool json = false;
};

constexpr const char* kExciteHelp = R"(The flight (docs/sysid.md, "Designing the identification flight"):
  (bi-copter) speed steps on the wheels along x (0, +v, 0, -v, 0, +v/2, -v/2, 0, 2 s each;
  rolling resistance, COM height), the take-off's hold, a take-off to the hover point at
  the box's centre, the sweeps, the landing where it took off, 1 s at rest.
Sweeps: four Schroeder-phased multi-sines on one harmonic grid f_k = k f_0, each channel
  on its own harmonics (k mod 4, so the four are orthogonal), faded in and out over 2 s:
    x    acceleration along x_W -> pitch   J_y, H, c_x, the drags
    y    acceleration along y_W -> roll    J_x, the drags
    z    vertical acceleration  -> thrust  F_max, k, tau_m
    yaw  yaw angle              -> yaw     J_z, c_q
  The attitude, thrust and body rates follow from the COM's acceleration (flatness).
Band: the attitude loop's bandwidth f_bw = K / (2 pi) (control.aerial.attitude_p_1_s):
  each channel sweeps f_bw / 4 .. 1.25 f_bw (roll, pitch, thrust: K_x, K_y; yaw: K_z);
  f_0 is half the lowest band edge, so --duration is at least 1 / f_0 + 4 s.
Amplitude: equal on every harmonic of a channel, the largest that keeps every setpoint
  within 85 % of the tilt (control.aerial.max_tilt_deg), body rate (max_rate_rad_s),
  rotor thrust (rotors.min/max_thrust_n), servo tilt, rate and torque-speed line
  (servos.*) and the box less the robot's half size and clearance.
--unknown names the parameters to excite (capsule fit's names); a channel none of them
  needs is left out. Default: all.)";

nlohmann::json LimitsJson(const std::vector<sysid::ExcitationLimit>& limits) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& l : limits) out.push_back({{"name", l.name}, {"value", l.value}, {"limit", l.limit}, {"t_s", l.t_s}});
  return out;
}

nlohmann::json DesignJson(const ExciteOptions& opts, const sysid::ExcitationDesign& d) {
  nlohmann::json channels = nlohmann::json::array();
  for (const auto& c : d.channels) {
    channels.push_back({{"name", c.name},
                        {"excites", c.excites},
                        {"parameters", c.parameters},
                        {"frequencies_hz", c.frequencies_hz},
                        {"amplitude", c.amplitude},
                        {"peak_accel", c.peak_accel},
                        {"peak_excursion", c.peak_excursion}});
  }
  const formats::Trajectory& tf = d.trajectory;
  return {{"out", opts.out_path},
          {"duration_s", tf.duration_s},
          {"setpoints", tf.setpoints.size()},
          {"period_s", d.period_s},
          {"hover_com_m", {d.hover_com_m[0], d.hover_com_m[1], d.hover_com_m[2]}},
          {"wheel_step_speed_mps", d.wheel_step_speed_mps},
          {"channels", channels},
          {"limits", LimitsJson(d.limits)},
          {"notes", d.notes}};
}

void PrintDesign(const ExciteOptions& opts, const sysid::ExcitationDesign& d) {
  const formats::Trajectory& tf = d.trajectory;
  std::cout << std::setprecision(4) << "identification flight for " << tf.robot << ": " << tf.duration_s << " s, "
            << tf.setpoints.size() << " setpoints at " << tf.rate_hz << " Hz; hover (COM) at (" << d.hover_com_m[0]
            << ", " << d.hover_com_m[1] << ", " << d.hover_com_m[2] << ") m; period " << d.period_s << " s\n";
  if (d.wheel_step_speed_mps > 0) std::cout << "  wheel speed steps: +-" << d.wheel_step_speed_mps << " m/s\n";
  for (const auto& c : d.channels) {
    std::cout << "  " << std::left << std::setw(4) << c.name << std::right << c.excites << ": " << c.frequencies_hz.size()
              << " harmonics " << c.frequencies_hz.front() << ".." << c.frequencies_hz.back() << " Hz, peak "
              << (c.name == "yaw" ? "angular acceleration " : "acceleration ") << c.peak_accel
              << (c.name == "yaw" ? " rad/s^2, angle " : " m/s^2, excursion ") << c.peak_excursion
              << (c.name == "yaw" ? " rad" : " m") << "; for";
    for (const auto& p : c.parameters) std::cout << " " << p;
    std::cout << "\n";
  }
  std::cout << "  limits (largest along the flight / limit):\n";
  for (const auto& l : d.limits) {
    std::cout << "    " << std::left << std::setw(26) << l.name << std::right << std::setw(10) << l.value << " / "
              << l.limit << " at t = " << l.t_s << " s\n";
  }
  for (const auto& n : d.notes) std::cout << "  note: " << n << "\n";
  std::cout << "wrote " << opts.out_path << "\n";
}

std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

void AddExciteCommand(CLI::App& app) {
  auto opts = std::make_shared<ExciteOptions>();
  auto* cmd = app.add_subcommand(
      "excite", "Design an identification flight (multi-sine attitude and thrust sweeps) as a trajectory.json");
  cmd->footer(kExciteHelp);
  opts->robot.AddTo(cmd);
  cmd->add_option("--out", opts->out_path, "trajectory.json to write (capsule simulate --trajectory, capsule upload)")
      ->required();
  cmd->add_option("--box", opts->box,
                  "The space the flight stays in, X0:X1,Y0:Y1,Z0:Z1 [m]; the robot stands at its centre on z = Z0")
      ->capture_default_str();
  cmd->add_option("--duration", opts->duration_s, "Length of the sweeps in the air [s], fades included")
      ->check(FinitePositive())
      ->capture_default_str();
  cmd->add_option("--seed", opts->seed, "Seed of each channel's time shift within its period")->capture_default_str();
  cmd->add_option("--unknown", opts->unknown,
                  "Comma-separated parameters to excite, as capsule fit names them (default: all)");
  cmd->add_option("--map", opts->map_path, "The map written into the trajectory (for capsule simulate --trajectory)");
  cmd->add_flag("--json", opts->json, "Print the design as one JSON object");
  cmd->callback([opts] {
    RefuseOutputsOverInputs({{"--out", opts->out_path}}, {opts->robot.Input(), {"--map", opts->map_path}});
    const robot::Robot robot = opts->robot.Load();
    sysid::ExcitationOptions options;
    options.box = sysid::ParseExcitationBox(opts->box);
    options.sweep_duration_s = opts->duration_s;
    options.seed = opts->seed;
    options.unknown = SplitNames(opts->unknown);
    options.map = opts->map_path;
    const sysid::ExcitationDesign design = sysid::DesignExcitation(robot, options);
    formats::WriteTrajectoryFile(design.trajectory, opts->out_path);
    if (opts->json) {
      PrintJson(DesignJson(*opts, design));
    } else {
      PrintDesign(*opts, design);
    }
  });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddExciteCommand, 75);
}  // namespace capsule::apps
