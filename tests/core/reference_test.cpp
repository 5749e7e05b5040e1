// Time from integer ticks (issue 13): the table reference and the float sine
// stay exact at tick counts where float(tick) / rate no longer is.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>

#include "kneectl/controller.hpp"
#include "kneectl/reference.hpp"

#include "scalar_test_support.hpp"

namespace {

template <typename Scalar>
kneectl::ReferenceTable<Scalar> ramp_table(std::uint64_t start) {
  kneectl::ReferenceTable<Scalar> t;
  t.tick[0] = start;
  t.angle_rad[0] = Scalar(0);
  t.tick[1] = start + 100;
  t.angle_rad[1] = Scalar(1);
  t.tick[2] = start + 300;
  t.angle_rad[2] = Scalar(-1);
  t.count = 3;
  return t;
}

template <typename Scalar>
class TableReference : public ::testing::Test {};
TYPED_TEST_SUITE(TableReference, kneectl::test::Scalars);

TYPED_TEST(TableReference, InterpolatesByTickAtAnySessionLength) {
  using S = TypeParam;
  // 2^40 ticks (348 years at 100 Hz): far past float's 2^24 exact integers.
  for (const std::uint64_t start : {std::uint64_t{0}, std::uint64_t{1} << 24, std::uint64_t{1} << 40}) {
    const kneectl::ReferenceTable<S> t = ramp_table<S>(start);
    ASSERT_TRUE(t.validate().ok());
    EXPECT_EQ(t.at(0), S(0));                 // held before the first point
    EXPECT_EQ(t.at(start), S(0));
    EXPECT_EQ(t.at(start + 50), S(0.5));      // exact: 50 / 100
    EXPECT_EQ(t.at(start + 75), S(0.75));
    EXPECT_EQ(t.at(start + 100), S(1));
    EXPECT_EQ(t.at(start + 200), S(0));       // halfway down the second segment
    EXPECT_EQ(t.at(start + 300), S(-1));
    EXPECT_EQ(t.at(start + 301), S(-1));      // held after the last
    EXPECT_EQ(t.at(~std::uint64_t{0}), S(-1));
  }
}

TYPED_TEST(TableReference, ValidationNamesTheTable) {
  using S = TypeParam;
  kneectl::ReferenceConfig<S> r;
  r.type = kneectl::ReferenceType::table;
  EXPECT_FALSE(r.validate().ok());  // no table
  kneectl::ReferenceTable<S> t = ramp_table<S>(0);
  r.table = &t;
  EXPECT_TRUE(r.validate().ok());
  t.tick[2] = t.tick[1];
  EXPECT_STREQ(r.validate().field, "table_file");
  t = ramp_table<S>(0);
  t.angle_rad[1] = std::numeric_limits<S>::quiet_NaN();
  EXPECT_FALSE(r.validate().ok());
  t.count = 0;
  EXPECT_FALSE(r.validate().ok());
}

TEST(ReferenceAtTick, DoubleKeepsTheAnswerFilesForm) {
  kneectl::ReferenceConfig<double> r;  // ramp_hold, the paper's
  for (std::uint64_t k : {0ull, 1ull, 250ull, 499ull, 500ull, 10000ull}) {
    EXPECT_EQ(kneectl::reference_at_tick(r, k, 100.0), kneectl::reference_rad(r, static_cast<double>(k) / 100.0));
  }
  r.type = kneectl::ReferenceType::sine;
  r.offset_rad = 0.7;
  r.amplitude_rad = 0.35;
  r.frequency_hz = 0.05;
  for (std::uint64_t k : {0ull, 1999ull, 2000ull, 4527ull, 6000ull}) {
    EXPECT_EQ(kneectl::reference_at_tick(r, k, 100.0), kneectl::reference_rad(r, static_cast<double>(k) / 100.0));
  }
}

TEST(ReferenceAtTick, FloatSineTakesItsPhaseFromTheTick) {
  kneectl::ReferenceConfig<float> rf;
  rf.type = kneectl::ReferenceType::sine;
  rf.offset_rad = 0.7f;
  rf.amplitude_rad = 0.35f;
  rf.frequency_hz = 0.05f;  // 2000 ticks per period at 100 Hz
  kneectl::ReferenceConfig<double> rd;
  rd.type = kneectl::ReferenceType::sine;
  rd.offset_rad = 0.7;
  rd.amplitude_rad = 0.35;
  rd.frequency_hz = 0.05;
  // Below one period nothing changes; far beyond 2^24 ticks the float
  // reference still agrees with double to float rounding (1e-6 rad), where
  // float(k) / rate would be off by up to 8 ticks (k = 2^26 + 7: t rounds by 0.07 s).
  double worst_old = 0.0;
  for (std::uint64_t k : {0ull, 7ull, 1999ull, (1ull << 26) + 7, (1ull << 26) + 1234, (1ull << 33) + 5}) {
    const double exact = kneectl::reference_at_tick(rd, k, 100.0);
    const float now = kneectl::reference_at_tick(rf, k, 100.0f);
    EXPECT_NEAR(static_cast<double>(now), exact, 1e-6) << "tick " << k;
    const float old = kneectl::reference_rad(rf, static_cast<float>(k) / 100.0f);
    worst_old = std::max(worst_old, std::abs(static_cast<double>(old) - exact));
    if (k < 2000) {
      EXPECT_EQ(now, old) << "tick " << k;
    }
  }
  EXPECT_GT(worst_old, 1e-3);  // the old form really was wrong there
}

TEST(ReferenceAtTick, TheControllerUsesTheTable) {
  kneectl::ReferenceTable<float> t = ramp_table<float>(0);
  t.angle_rad[2] = -0.3f;  // inside the default range of motion (−20°), which validate() requires since issue 20
  kneectl::ControllerConfig<float> c{};
  c.reference.type = kneectl::ReferenceType::table;
  c.reference.table = &t;
  ASSERT_TRUE(c.validate().ok());
  kneectl::HybridController<float> ctl(c);
  for (int k = 0; k < 50; ++k) static_cast<void>(ctl.tick(0.0f));
  EXPECT_EQ(ctl.tick(0.0f).reference_rad, 0.5f);
}

}  // namespace
