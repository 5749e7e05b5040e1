// fast_math.hpp (issue 24): the firmware estimator's exp, sin and cos in
// float against the standard functions in double, over the ranges whose
// accuracy fast_math.hpp states, on a dense grid plus the edges.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "kneectl/fast_math.hpp"

namespace {

// fast_math.hpp's stated bounds.
constexpr double kExpMaxRelativeError = 4e-7;
constexpr double kSinCosMaxAbsoluteError = 3e-7;

TEST(FastMath, ExpRelativeErrorOverItsRange) {
  double worst = 0.0;
  double worst_model = 0.0;  // over the estimator's arguments: d4 φ, d6 φ for φ in [-1, 3] rad
  constexpr int kPoints = 400000;
  for (int i = 0; i <= kPoints; ++i) {
    const float x = -87.0f + 175.0f * static_cast<float>(i) / static_cast<float>(kPoints);
    const double exact = std::exp(static_cast<double>(x));
    const double err = std::fabs(static_cast<double>(kneectl::fast_math::exp(x)) - exact) / exact;
    worst = std::max(worst, err);
    if (x >= -30.0f && x <= 12.0f) worst_model = std::max(worst_model, err);
  }
  std::printf("fast exp: max relative error %.3g over [-87, 88], %.3g over [-30, 12]\n", worst, worst_model);
  EXPECT_LE(worst, kExpMaxRelativeError);
  EXPECT_EQ(kneectl::fast_math::exp(0.0f), 1.0f);
}

TEST(FastMath, ExpEdgesAreStdExpsWithoutErrno) {
  EXPECT_EQ(kneectl::fast_math::exp(89.0f), std::numeric_limits<float>::infinity());
  EXPECT_EQ(kneectl::fast_math::exp(std::numeric_limits<float>::infinity()), std::numeric_limits<float>::infinity());
  EXPECT_EQ(kneectl::fast_math::exp(-88.0f), 0.0f);
  EXPECT_EQ(kneectl::fast_math::exp(-std::numeric_limits<float>::infinity()), 0.0f);
  EXPECT_TRUE(std::isnan(kneectl::fast_math::exp(std::numeric_limits<float>::quiet_NaN())));
  // Just inside the ends: finite, and within the bound.
  for (const float x : {88.7f, -87.3f}) {
    const double exact = std::exp(static_cast<double>(x));
    EXPECT_LE(std::fabs(static_cast<double>(kneectl::fast_math::exp(x)) - exact) / exact, kExpMaxRelativeError) << x;
  }
  // The double form is std::exp itself.
  EXPECT_EQ(kneectl::fast_math::exp(0.3), std::exp(0.3));
}

TEST(FastMath, SinCosAbsoluteErrorOverItsRange) {
  double worst = 0.0;
  constexpr int kPoints = 800000;
  for (int i = 0; i <= kPoints; ++i) {
    const float x = -400.0f + 800.0f * static_cast<float>(i) / static_cast<float>(kPoints);
    const kneectl::fast_math::SinCos<float> sc = kneectl::fast_math::sincos(x);
    const double xd = static_cast<double>(x);
    worst = std::max(worst, std::fabs(static_cast<double>(sc.sin) - std::sin(xd)));
    worst = std::max(worst, std::fabs(static_cast<double>(sc.cos) - std::cos(xd)));
  }
  std::printf("fast sin/cos: max absolute error %.3g over [-400, 400] rad\n", worst);
  EXPECT_LE(worst, kSinCosMaxAbsoluteError);
  // Beyond 1e5 rad, and for NaN or inf: NaN, which the estimator's finite() reports.
  for (const float x : {2e5f, -1e9f, std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()}) {
    const kneectl::fast_math::SinCos<float> sc = kneectl::fast_math::sincos(x);
    EXPECT_TRUE(std::isnan(sc.sin) && std::isnan(sc.cos)) << x;
  }
}

}  // namespace
