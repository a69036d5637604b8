#include "capsule/ocp/wheel_contact.h"

#include <algorithm>
#include <sstream>

namespace capsule::ocp {

double MinWheelNormalForce(const OcpParams& p, const OcpSettings& s) {
  return s.wheel_normal_force_margin * p.wheel.total_mass_kg * p.wheel.gravity_mps2 / 2;
}

WheelContactSlack ContactSlack(const OcpParams& p, const OcpSettings& s, const WheelKnots& k) {
  const double min_normal_n = MinWheelNormalForce(p, s);
  WheelContactSlack slack;
  for (size_t i = 0; i < k.normal_n.size(); ++i) {
    for (int w = 0; w < 2; ++w) {
      const double normal = k.normal_n[i][w] - min_normal_n;
      const double friction = p.friction_coefficient * k.normal_n[i][w] - k.friction_n[i][w];
      if (normal < slack.normal_n) {
        slack.normal_n = normal;
        slack.normal_knot = static_cast<int>(i);
        slack.normal_wheel = w + 1;
      }
      if (friction < slack.friction_n) {
        slack.friction_n = friction;
        slack.friction_knot = static_cast<int>(i);
        slack.friction_wheel = w + 1;
      }
    }
  }
  return slack;
}

std::string ContactShortfall::limit() const {
  return "wheel " + std::to_string(wheel) + (normal ? " normal force" : " friction");
}

std::string ContactShortfall::Describe(double t0_s) const {
  std::ostringstream m;
  m << std::fixed;
  m.precision(2);
  m << limit() << " at t = " << t0_s + t_s << " s: ";
  if (normal) {
    m << "the motion needs " << normal_n << " N";
    if (normal_n <= 0) m << ", a ground that pulls";
    m << "; margin " << min_normal_n << " N";
  } else {
    m << "the motion needs " << friction_n << " N of friction on " << normal_n << " N of normal force; mu "
      << friction_coefficient << " allows " << friction_coefficient * normal_n << " N";
  }
  return m.str();
}

std::optional<ContactShortfall> WorstContactShortfall(const OcpParams& p, const OcpSettings& s, const WheelKnots& k,
                                                      double tolerance_n) {
  const WheelContactSlack slack = ContactSlack(p, s, k);
  if (std::min(slack.normal_n, slack.friction_n) >= -tolerance_n) return std::nullopt;
  ContactShortfall f;
  // The normal force first: where a wheel lacks it, its friction lacks too (mu N_i is
  // small or negative), and the friction row only follows.
  f.normal = slack.normal_n < -tolerance_n;
  f.knot = f.normal ? slack.normal_knot : slack.friction_knot;
  f.wheel = f.normal ? slack.normal_wheel : slack.friction_wheel;
  f.t_s = k.t_s[f.knot];
  f.normal_n = k.normal_n[f.knot][f.wheel - 1];
  f.friction_n = k.friction_n[f.knot][f.wheel - 1];
  f.min_normal_n = MinWheelNormalForce(p, s);
  f.friction_coefficient = p.friction_coefficient;
  return f;
}

}  // namespace capsule::ocp
