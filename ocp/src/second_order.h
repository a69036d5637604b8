// Second derivatives with nested Ceres Jets (internal to capsule::ocp): a function
// y(z) evaluated on Jet2<K> = ceres::Jet<InnerJet<K>, K>, with K of its inputs seeded
// in both levels, carries y, dy/dz_s (in .a.v and in .v[s].a) and
// d2y / dz_s dz_t = y.v[s].v[t] for the seeded inputs s, t.
//
// Why the InnerJet wrapper: the templated models build constants as T(1) or T(m);
// ceres::Jet's constructor from its scalar is explicit, so a plain
// Jet<Jet<double, K>, K> cannot be built from a double. InnerJet is a
// ceres::Jet<double, K> that converts from double implicitly; all arithmetic and
// functions are Ceres' own (found through the base class), only the comparisons of
// two inner Jets (Ceres' comparison templates do not see the derived type) are spelled
// out here, comparing the value parts as Ceres does.
//
// Only inputs a function is nonlinear in need seeding: an input that enters linearly
// with constant coefficients has no second derivative, so each model names its
// nonlinear inputs (kHessianVars), which keeps K and the cost, ~K^2 per operation, small.
#pragma once

#include <ceres/jet.h>

#include <Eigen/Core>

#include <array>
#include <type_traits>

namespace capsule::ocp::internal {

template <int K>
struct InnerJet : ceres::Jet<double, K> {
  using Base = ceres::Jet<double, K>;
  InnerJet() = default;
  InnerJet(double value) : Base(value) {}  // NOLINT(runtime/explicit): constants in the models
  InnerJet(const Base& b) : Base(b) {}     // NOLINT(runtime/explicit): results of Ceres' operators
};

#define CAPSULE_OCP_INNER_JET_COMPARISON(op)                                                              \
  template <int K>                                                                                         \
  bool operator op(const InnerJet<K>& a, const InnerJet<K>& b) {                                           \
    return a.a op b.a;                                                                                     \
  }                                                                                                        \
  template <int K, class S, std::enable_if_t<std::is_arithmetic_v<S>>* = nullptr>                         \
  bool operator op(const InnerJet<K>& a, S b) {                                                            \
    return a.a op b;                                                                                       \
  }                                                                                                        \
  template <int K, class S, std::enable_if_t<std::is_arithmetic_v<S>>* = nullptr>                         \
  bool operator op(S a, const InnerJet<K>& b) {                                                            \
    return a op b.a;                                                                                       \
  }
CAPSULE_OCP_INNER_JET_COMPARISON(<)
CAPSULE_OCP_INNER_JET_COMPARISON(<=)
CAPSULE_OCP_INNER_JET_COMPARISON(>)
CAPSULE_OCP_INNER_JET_COMPARISON(>=)
CAPSULE_OCP_INNER_JET_COMPARISON(==)
CAPSULE_OCP_INNER_JET_COMPARISON(!=)
#undef CAPSULE_OCP_INNER_JET_COMPARISON

template <int K>
using Jet2 = ceres::Jet<InnerJet<K>, K>;

// z (NZ values) as Jet2<K>, inputs vars[s] seeded as variable s in both levels.
template <int K, int NZ>
void SeedSecondOrder(const double* z, const std::array<int, K>& vars, Jet2<K>* out) {
  for (int i = 0; i < NZ; ++i) out[i] = Jet2<K>(InnerJet<K>(z[i]));
  for (int s = 0; s < K; ++s) out[vars[s]] = Jet2<K>(InnerJet<K>(ceres::Jet<double, K>(z[vars[s]], s)), s);
}

}  // namespace capsule::ocp::internal

namespace Eigen {
template <int K>
struct NumTraits<capsule::ocp::internal::InnerJet<K>> : NumTraits<ceres::Jet<double, K>> {
  using Real = capsule::ocp::internal::InnerJet<K>;
  using NonInteger = capsule::ocp::internal::InnerJet<K>;
  using Nested = capsule::ocp::internal::InnerJet<K>;
  using Literal = capsule::ocp::internal::InnerJet<K>;
};
// Ceres' functions of the outer Jet multiply an inner result (a plain Jet) with the
// outer derivative vector (of InnerJets).
template <int K, typename Op>
struct ScalarBinaryOpTraits<ceres::Jet<double, K>, capsule::ocp::internal::InnerJet<K>, Op> {
  using ReturnType = capsule::ocp::internal::InnerJet<K>;
};
template <int K, typename Op>
struct ScalarBinaryOpTraits<capsule::ocp::internal::InnerJet<K>, ceres::Jet<double, K>, Op> {
  using ReturnType = capsule::ocp::internal::InnerJet<K>;
};
}  // namespace Eigen
