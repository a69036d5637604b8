#include "capsule/sysid/servo_fit.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace capsule::sysid {

ServoFitResult FitServo(const LogSeries& log, const robot::Robot& prior, const ServoFitOptions& options) {
  ServoFitResult result;
  FitParameter& p = result.time_constant;
  p.key = "servos.time_constant_s";
  p.prior = prior.servos.time_constant_s;
  p.estimate = p.prior;
  if (log.servo_cmd_rad.empty() || log.servo_rad.empty() || log.mode.empty()) {
    result.summary = "servo fit: the log has no servo_cmd_rad and servo_rad (tilt command and angle)";
    return result;
  }
  LogSeries used;
  used.source = log.source;
  used.mode = log.mode;
  used.servo_cmd_rad = log.servo_cmd_rad;
  used.servo_rad = log.servo_rad;
  AlignOptions align;
  align.rate_hz = options.rate_hz;
  align.max_gap_s = 5.0 / options.rate_hz;
  const AlignedLog a = AlignLog(used, align);
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(a.t_s.size());
  const double dt = 1.0 / options.rate_hz;
  const double max_step = 0.95 * prior.servos.rate_limit_deg_s * M_PI / 180.0 * dt;
  const int servos = std::min(a.series.servo_cmd_rad.dims(), a.series.servo_rad.dims());
  const int max_delay = static_cast<int>(std::floor(options.max_delay_s * options.rate_hz + 1e-9));
  auto in_air = [&](std::ptrdiff_t k) {
    return a.valid[static_cast<std::size_t>(k)] &&
           static_cast<LogMode>(static_cast<int>(a.series.mode.values(k, 0))) == LogMode::kAir;
  };
  double best_rss = 1e300, best_a = 0.0, best_sxx = 0.0;
  std::size_t best_n = 0;
  int best_d = 0;
  for (int d = 0; d <= max_delay; ++d) {
    double sxy = 0.0, sxx = 0.0, syy = 0.0;
    std::size_t count = 0;
    for (std::ptrdiff_t k = 0; k + 1 + d < n; ++k) {
      if (!in_air(k) || !in_air(k + 1 + d) || !in_air(k + d)) continue;
      for (int i = 0; i < servos; ++i) {
        const double c = a.series.servo_cmd_rad.values(k, i);
        const double th0 = a.series.servo_rad.values(k + d, i), th1 = a.series.servo_rad.values(k + 1 + d, i);
        if (std::abs(th1 - th0) >= max_step) continue;  // rate-limited: not the linear lag
        const double x = th0 - c, y = th1 - c;
        sxy += x * y;
        sxx += x * x;
        syy += y * y;
        ++count;
      }
    }
    if (count < 2 || !(sxx > 0.0)) continue;
    const double aa = sxy / sxx;
    const double rss = std::max(0.0, syy - aa * sxy) / static_cast<double>(count);
    if (rss < best_rss) {
      best_rss = rss;
      best_a = aa;
      best_sxx = sxx;
      best_n = count;
      best_d = d;
    }
  }
  result.steps = best_n;
  result.delay_s = best_d * dt;
  std::ostringstream s;
  if (static_cast<double>(best_n) * dt / std::max(servos, 1) < 1.0) {
    s << log.source << ": servo fit: " << static_cast<double>(best_n) * dt / std::max(servos, 1)
      << " s of in-air servo steps; it needs at least 1 s";
    result.summary = s.str();
    return result;
  }
  result.status = FitStatus::kConverged;
  const double var_a = best_rss * static_cast<double>(best_n) / (static_cast<double>(best_n) - 1) / best_sxx;
  if (best_a > 0.0 && best_a < 1.0) {
    const double la = std::log(best_a);
    const double tau = -dt / la;
    const double sigma = dt * std::sqrt(var_a) / (best_a * la * la);
    if (sigma < 0.3 * tau) {
      p.estimate = tau;
      p.sigma = sigma;
      p.identifiable = true;
    }
  }
  s << "servo fit on " << best_n << " in-air servo steps, reading delay " << result.delay_s * 1e3
    << " ms, residual RMS " << std::sqrt(best_rss) << " rad"
    << (p.identifiable ? "" : "; the commands do not move the servos enough: time constant not identifiable");
  result.summary = s.str();
  return result;
}

}  // namespace capsule::sysid
