// The estimator's correction step alone (issue 24): against the textbook
// (I − K H) P, which the Joseph form equals for the optimal gain, within
// 1e-12, and P exactly symmetric after every correction. Both with and
// without the disturbance state (whose 6×6 P is rebuilt from its blocks).
// A change to the Joseph form (say a doubled R K Kᵀ, which a whole-run test
// barely sees) moves P by ~R K0² ≈ 1e-6 here.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <algorithm>
#include <cstdint>
#include <cstdio>

#include "kneectl/fatigue_estimator.hpp"

namespace {

using kneectl::FatigueEstimator;
using kneectl::FatigueEstimatorConfig;
using kneectl::FatigueEstimatorState;
namespace ix = kneectl::estimator_index;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

// A deterministic pseudo-random generator for the test's covariances.
struct Lcg {
  std::uint64_t x = 0x9e3779b97f4a7c15ull;
  double next() {  // uniform in [-1, 1)
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(x >> 11) * 0x1.0p-52 - 1.0;
  }
};

// The full 6×6 P of the state (the sixth row and column 0 without d).
Matrix6 full_p(const FatigueEstimatorState<double>& s) {
  Matrix6 p = Matrix6::Zero();
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) p(i, j) = s.p[i * 5 + j];
    p(i, 5) = s.p_zd[i];
    p(5, i) = s.p_zd[i];
  }
  p(5, 5) = s.p_dd;
  return p;
}

// A symmetric positive definite P on the states' own scales (θ in rad, ω in
// rad/s, α and δ in [0, 1], s ~ 1, d in N·m), random correlations.
void random_covariance(FatigueEstimatorState<double>& s, Lcg& rng, bool with_d) {
  const Vector6 scale = (Vector6() << 1e-3, 2e-2, 3e-2, 6e-2, 0.1, with_d ? 0.5 : 0.0).finished();
  Matrix6 l = Matrix6::Zero();
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j <= i; ++j) l(i, j) = (i == j ? 1.0 + 0.5 * rng.next() : 0.6 * rng.next());
  const Matrix6 p = scale.asDiagonal() * (l * l.transpose()) * scale.asDiagonal();
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) s.p[i * 5 + j] = p(i, j);
    s.p_zd[i] = p(i, 5);
  }
  s.p_dd = p(5, 5);
  s.z[ix::theta] = 0.3 + 0.1 * rng.next();
  s.z[ix::omega] = 0.1 * rng.next();
  s.z[ix::activation] = 0.5 + 0.2 * rng.next();
  s.z[ix::fatigue_deficit] = 0.2 + 0.1 * rng.next();
  s.z[ix::strength] = 1.0 + 0.1 * rng.next();
  s.disturbance_Nm = rng.next();
  s.started = true;
}

void check_corrections(double disturbance_noise) {
  FatigueEstimatorConfig<double> cfg{};
  cfg.disturbance_noise_Nm_per_sqrt_s = disturbance_noise;
  const bool with_d = disturbance_noise > 0.0;
  const kneectl::PlantParams<double> model{};
  const FatigueEstimator<double> est(model, cfg, 0.01, 10);
  ASSERT_EQ(est.with_disturbance(), with_d);
  const double r = cfg.angle_noise_rad * cfg.angle_noise_rad;
  Lcg rng;
  FatigueEstimatorState<double> s{};
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    // Every tenth trial continues from the last posterior (after a
    // prediction), so corrections also run on P's the filter made itself.
    if (trial % 10 == 0) random_covariance(s, rng, with_d);
    else est.predict(s, 2.0 * rng.next(), 0.5 + 0.5 * rng.next());
    const Matrix6 p = full_p(s);
    const double theta = s.z[ix::theta] + 1e-3 * rng.next();
    // Textbook: K = P Hᵀ / (H P Hᵀ + R), P ← (I − K H) P, H = e0.
    const Vector6 k = p.col(0) / (p(0, 0) + r);
    Matrix6 i_kh = Matrix6::Identity();
    i_kh.col(0) -= k;
    const Matrix6 expected = i_kh * p;
    est.correct(s, theta);
    const Matrix6 got = full_p(s);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        const double dev = std::abs(got(i, j) - expected(i, j));
        worst = std::max(worst, dev);
        ASSERT_LE(dev, 1e-12) << "trial " << trial << " P(" << i << "," << j << ")";
      }
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j)
        ASSERT_EQ(s.p[i * 5 + j], s.p[j * 5 + i]) << "trial " << trial << ": P not exactly symmetric";
  }
  std::printf("correction vs (I - K H) P, %s: worst |dev| %.3g over 200 corrections\n",
              with_d ? "with d" : "without d", worst);
}

TEST(EstimatorCorrection, JosephFormEqualsIMinusKHPWithoutDisturbance) { check_corrections(0.0); }
TEST(EstimatorCorrection, JosephFormEqualsIMinusKHPWithDisturbance) { check_corrections(0.14); }

// The disturbance's gain is P_d0 / S: the mean moves by it times the innovation.
TEST(EstimatorCorrection, DisturbanceMeanMovesByItsGain) {
  FatigueEstimatorConfig<double> cfg{};
  cfg.disturbance_noise_Nm_per_sqrt_s = 0.14;
  const FatigueEstimator<double> est(kneectl::PlantParams<double>{}, cfg, 0.01, 10);
  Lcg rng;
  FatigueEstimatorState<double> s{};
  random_covariance(s, rng, true);
  const double r = cfg.angle_noise_rad * cfg.angle_noise_rad;
  const double gain = s.p_zd[0] / (s.p[0] + r);
  const double before = s.disturbance_Nm;
  const double innovation = 2e-3;
  est.correct(s, s.z[ix::theta] + innovation);
  EXPECT_NEAR(s.disturbance_Nm - before, gain * innovation, 1e-15);
  EXPECT_NE(gain, 0.0);
}

}  // namespace
