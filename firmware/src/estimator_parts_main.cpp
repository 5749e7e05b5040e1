// The firmware-grade fatigue estimator's parts, each timed on its own under
// QEMU -icount (issue 24; docs/firmware.md section 11): correct(), predict()
// over one tick, and predict() over two ticks, whose difference is one more
// RK4 substep of the mean (predict spans ticks with one covariance step and
// as many mean steps as ticks). On the paper model with the default tuning,
// from a state reached by 300 ticks of stimulation, with and without the
// disturbance state; each part is run from the same saved state 64 times
// and the mean printed in timer counts (40 ns; at shift 7 one count is
// 0.3125 of an instruction), less the cost of the two timer reads.
#include <cstdint>

#include "kneectl/fatigue_estimator_fast.hpp"
#include "kneectl_fw/paper_figures.hpp"
#include "mps2_an386.hpp"
#include "semihosting.hpp"

namespace {
namespace sh = kneectl_fw::semihosting;
namespace hw = kneectl_fw::mps2;

volatile float g_sink = 0.0f;

std::uint32_t cycles() noexcept { return ~hw::reg(hw::timer0_value); }

void put(const char* s) noexcept { sh::write(s); }

template <typename Part>
std::uint32_t mean_counts(const kneectl::FastFatigueEstimatorState<float>& start, std::uint32_t calibration,
                          Part&& part) noexcept {
  constexpr std::uint32_t kRuns = 64;
  std::uint32_t sum = 0;
  for (std::uint32_t i = 0; i < kRuns; ++i) {
    kneectl::FastFatigueEstimatorState<float> s = start;
    const std::uint32_t a = cycles();
    part(s);
    const std::uint32_t b = cycles();
    sum += b - a - calibration;
    g_sink = s.z[kneectl::estimator_index::fatigue_deficit];
  }
  return (sum + kRuns / 2) / kRuns;
}

void report(const char* name, std::uint32_t counts) noexcept {
  put("estimator_part ");
  put(name);
  put(" counts ");
  kneectl_fw::text::put_uint(put, counts);
  put("\n");
}

void measure(float disturbance_noise, const char* suffix) noexcept {
  const kneectl::PlantParams<float> model{};
  kneectl::FatigueEstimatorConfig<float> config{};
  config.disturbance_noise_Nm_per_sqrt_s = disturbance_noise;
  const kneectl::FastFatigueEstimator<float> est(model, config, 0.01f, 10);
  kneectl::FastFatigueEstimatorState<float> s{};
  est.reset(s);
  float theta = 0.0f;
  for (int k = 0; k < 300; ++k) {  // stimulation: α, δ and θ away from rest, P filled in
    est.correct(s, theta);
    est.predict(s, 5.0f, 0.4f);
    theta += 0.002f;
  }
  const std::uint32_t a = cycles();
  const std::uint32_t b = cycles();
  const std::uint32_t calibration = b - a;
  char name[40];
  const auto named = [&](const char* part) noexcept {
    std::uint32_t i = 0;
    for (const char* p = part; *p != '\0'; ++p) name[i++] = *p;
    for (const char* p = suffix; *p != '\0'; ++p) name[i++] = *p;
    name[i] = '\0';
    return name;
  };
  report(named("correct"), mean_counts(s, calibration, [&](auto& x) noexcept { est.correct(x, theta); }));
  report(named("predict_1_tick"), mean_counts(s, calibration, [&](auto& x) noexcept { est.predict(x, 5.0f, 0.4f); }));
  report(named("predict_2_ticks"),
         mean_counts(s, calibration, [&](auto& x) noexcept { est.predict(x, 5.0f, 0.4f, 2); }));
}

}  // namespace

extern "C" int kneectl_fw_main() {
  hw::reg(hw::timer0_ctrl) = 0;
  hw::reg(hw::timer0_reload) = 0xFFFFFFFFu;
  hw::reg(hw::timer0_value) = 0xFFFFFFFFu;
  hw::reg(hw::timer0_ctrl) = 1u;
  measure(0.0f, "");
  measure(0.14f, "_with_d");
  put("estimator parts ok\n");
  return 0;
}
