// The golden-section search both the cruise speed (dynamics) and the aerial fit's
// one-dimensional searches (sysid) use: its stop rules and its tie rule.
#include "capsule/dynamics/golden_section.h"

#include <gtest/gtest.h>

#include <cmath>

namespace capsule::dynamics {
namespace {

TEST(GoldenSection, AWidthRuleBracketsTheMinimumToThatWidth) {
  int evaluations = 0;
  auto f = [&](double x) {
    ++evaluations;
    return (x - 0.3) * (x - 0.3);
  };
  GoldenSectionRule rule;
  rule.min_width = 1e-9;
  const GoldenSectionBracket b = GoldenSection(f, 0.0, 1.0, rule);
  EXPECT_LE(b.hi - b.lo, 1e-9);
  EXPECT_LE(b.lo, 0.3);
  EXPECT_GE(b.hi, 0.3);
  EXPECT_NEAR(b.Middle(), 0.3, 1e-9);
  // Each step shrinks the bracket by 0.618 and costs one evaluation: ceil(ln 1e-9 / ln 0.618) = 44.
  EXPECT_EQ(evaluations, 2 + 44);
}

TEST(GoldenSection, AStepRuleTakesThatManySteps) {
  int evaluations = 0;
  auto f = [&](double x) {
    ++evaluations;
    return std::abs(x - 2.0);
  };
  GoldenSectionRule rule;
  rule.max_steps = 12;
  const GoldenSectionBracket b = GoldenSection(f, 0.0, 4.0, rule);
  EXPECT_EQ(evaluations, 2 + 12);
  EXPECT_NEAR(b.hi - b.lo, 4.0 * std::pow((std::sqrt(5.0) - 1) / 2, 12), 1e-12);
  EXPECT_NEAR(b.BetterInner(), 2.0, b.hi - b.lo);
}

TEST(GoldenSection, TheTieRuleChoosesTheSideKeptOnEqualValues) {
  auto flat = [](double) { return 1.0; };
  GoldenSectionRule rule;
  rule.max_steps = 20;
  rule.tie_keeps_lower = true;
  const GoldenSectionBracket lower = GoldenSection(flat, 0.0, 1.0, rule);
  rule.tie_keeps_lower = false;
  const GoldenSectionBracket upper = GoldenSection(flat, 0.0, 1.0, rule);
  EXPECT_EQ(lower.lo, 0.0);
  EXPECT_LT(lower.hi, 1e-3);
  EXPECT_EQ(upper.hi, 1.0);
  EXPECT_GT(upper.lo, 1.0 - 1e-3);
  EXPECT_EQ(upper.BetterInner(), upper.x2);  // a tie: the upper inner point
}

}  // namespace
}  // namespace capsule::dynamics
