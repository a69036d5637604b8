// The aerial fit's residual of one in-air sample (aerial_fit.h: r_f, r_w) and its
// Jacobian over the fit's normalised unknowns, written out by hand. The fit solves with
// this Jacobian; EvaluateAerialResidualAutoDiff is the same residual differentiated by
// Ceres' automatic differentiation, the reference it is checked against
// (tests/sysid/aerial_residual_test.cc, also against central finite differences).
//
// Unknowns: z_j, the parameter p_j = prior_j + scale_j z_j (the order of AerialUnknown),
// and the accelerometer bias b_f (m/s^2, 3). With F = F_max, w1 = F (1 - k), w2 = F k,
// d = (-c_x, 0, H), m = mass + payload, all in B (FLU), SI units:
//   F_0   = w1 a1 + w2 a2,  F_B = F_0 - c_d v_B - c_rd e
//   tau_B = w1 m1 + w2 m2 + d x (w1 t_a1 + w2 t_a2 - c_rd t_e) - c_q (w1 s1 + w2 s2) - c_rd g - c_rm h
//   r_f   = (f - b_f - F_B / m) / sigma_f                                      (3)
//   r_w,a = (w_dot,a - (tau_B,a - (w x J w)_a - q_a) / J_a) / sigma_w,  J = diag(J_x, J_y, J_z)  (3)
// with q = dh_r/dt + w x h_r the torque of the rotors' and the tilting assemblies' own
// angular momentum h_r (known from the robot file, AerialSample::hr).
// The torque side's terms are averages over the samples k - N .. k + N with the weights of
// AveragingWeights: the gyro's derivative w_dot is a weighted mean of the true angular
// acceleration over +-N samples, and the model's is averaged the same way, so that the
// fast part of the torque, which the derivative attenuates, is attenuated in the model as
// well (without it the inertia comes out high by that part's share).
// so that dr_f/dp = -(dF_B/dp) / (m sigma_f), dr_f/dm = F_B / (m^2 sigma_f),
// dr_w,a/dp = -(dtau_B,a/dp) / (J_a sigma_w) for the wrench parameters, and
// dr_w,a/dJ_b = ((d(w x J w)_a/dJ_b) / J_a + delta_ab (tau_B,a - (w x J w)_a - q_a) / J_a^2) / sigma_w.
#pragma once

#include <array>
#include <vector>

namespace capsule::sysid {

// The estimated parameters, in the order of the residual's unknowns.
enum AerialUnknown {
  kMaxThrust, kQuadratic, kDragTorque, kJx, kJy, kJz, kHeight, kComX, kDrag, kRotorDrag, kRotorDragMoment, kMass,
  kAerialUnknownCount
};

// One in-air sample, everything the residual needs, in B (FLU) and SI units.
struct AerialSample {
  double f[3];       // measured specific force
  double wdot[3];    // differentiated gyro
  double w[3];       // gyro
  double v_B[3];     // R_WB^T v_WB_W (zero without a velocity signal)
  double payload_kg; // the known payload changes up to this sample, summed
  // The wrench is linear in the lagged thrust terms: with F_i = F_max ((1 - k) l1_i + k l2_i)
  // (l1_i, l2_i the lags of s_V u_i and s_V u_i^2), F_B = F_max ((1 - k) a1 + k a2), and
  // tau_B = F_max ((1 - k) m1 + k m2) + d x F_B - c_q F_max ((1 - k) s1 + k s2), where
  // a = sum_i l_i t_i, m = sum_i l_i p_i x t_i, s = sum_i s_i l_i t_i, d = (-c_x, 0, H).
  // a1, a2 and rd_e as sampled (the force side); m1, m2, s1, s2, rd_g, rd_h, ww and the
  // lever's t_a1, t_a2, t_rd_e averaged over the gyro derivative's window (the torque
  // side: AveragingWeights).
  double a1[3], a2[3], m1[3], m2[3], s1[3], s2[3];
  double t_a1[3], t_a2[3];
  // Rotor drag (multirotor.h) is linear in c_rd and c_rm: with n_i the rotor speed fraction
  // and v_i the in-plane velocity, F_rd = -c_rd e, tau_rd = -c_rd (g + d x e) - c_rm h with
  // e = sum_i n_i v_i, g = sum_i n_i p_i x v_i, h = sum_i n_i t_i x v_B.
  double rd_e[3], rd_g[3], rd_h[3];
  double t_rd_e[3];
  // The gyro's products (w_y w_z, w_z w_x, w_x w_y): w x J w = ((J_z - J_y) ww_0,
  // (J_x - J_z) ww_1, (J_y - J_x) ww_2).
  double ww[3];
  // q = dh_r/dt + w x h_r (N m), h_r = sum_i s_i I_p Omega_max n_i t_i + I_a sum_i
  // theta_i_dot y_B the propellers' spin and the tilting assemblies' angular momentum in B
  // (docs/sysid.md): dh_r/dt by the gyro's derivative filter, w x h_r averaged as ww. Its
  // parameters are the robot file's (held); 0 for a rigid body.
  double hr[3];
};

// The parameters' priors and scales (p = prior + scale z) and the residual groups'
// normalisations.
struct AerialResidualModel {
  std::array<double, kAerialUnknownCount> prior{};
  std::array<double, kAerialUnknownCount> scale{};
  double sigma_f = 1.0;  // m/s^2
  double sigma_w = 1.0;  // rad/s^2
};

// The weights c_-N..c_N (2N + 1, symmetric, summing to 1) of the torque side's average:
// the centred Savitzky-Golay derivative sum_j j w_k+j / (dt sum_j j^2) is, summed by parts,
// sum_m K_m (w_m - w_m-1) / dt, a kernel's weights K_m of the mean of w_dot over each step
// (K_m = sum_{j >= m} j / sum_j j^2 for m >= 1, mirrored); each step's mean is taken as the
// trapezoid of its ends. Exact when w_dot is linear within each step (N = 2: 0.1, 0.25,
// 0.3, 0.25, 0.1): the model's torque has a kink at every sample, where the commands and
// the servos' rates step.
std::vector<double> AveragingWeights(int half_width);

// Columns of the Jacobian: the kAerialUnknownCount z_j, then the 3 bias components.
constexpr int kAerialJacobianColumns = kAerialUnknownCount + 3;

// The 6 residuals r (r_f then r_w) at unknowns z (kAerialUnknownCount) and bias (3); with
// jacobian non-null also dr/d(z, b_f), row-major 6 x kAerialJacobianColumns.
void EvaluateAerialResidual(const AerialSample& s, const AerialResidualModel& model, const double* z,
                            const double* bias, double* r, double* jacobian);

// The same by automatic differentiation (the reference of the written-out Jacobian).
void EvaluateAerialResidualAutoDiff(const AerialSample& s, const AerialResidualModel& model, const double* z,
                                    const double* bias, double* r, double* jacobian);

}  // namespace capsule::sysid
