// The paper scenario (ClosedLoopConfig<float>{}: 10,001 ticks at 100 Hz,
// plant + controller + RK4, all float) on the Cortex-M4F, then the spec §8
// figures over semihosting in the format of paper_figures.hpp. The same run
// is repeated through the C API (kneectl_tick) driving the same plant, to
// show the C entry point ticks the very same controller on the target.
// Exit status: 0 run completed and the C API run matched bit for bit,
// 3 the loop did not complete, 4 the C API run differed.
#include <cstdint>
#include <cstring>

#include "kneectl/closed_loop.hpp"
#include "kneectl/kneectl.h"
#include "kneectl_fw/paper_figures.hpp"
#include "semihosting.hpp"

namespace {

using Scalar = float;
namespace sh = kneectl_fw::semihosting;

constexpr std::uint64_t max_ticks = 20001;

// θ of every tick of the C++ run, kept for the C API comparison (40 KiB of
// static RAM; the board has 4 MiB).
Scalar g_theta[max_ticks];
std::uint8_t g_mode[max_ticks];

bool same_bits(Scalar a, Scalar b) noexcept { return std::memcmp(&a, &b, sizeof a) == 0; }

// Same loop as ClosedLoop::run, with the controller behind the C API.
bool capi_run_matches(const kneectl::ClosedLoopConfig<Scalar>& config, std::uint64_t recorded) noexcept {
  kneectl_params params;
  kneectl_default_params(&params);
  static kneectl_controller ctrl;
  if (kneectl_init(&ctrl, &params) != KNEECTL_OK) return false;
  const kneectl::KneePlant<Scalar> plant(config.plant);
  const kneectl::Rk4Stepper<Scalar> stepper{config.substeps};
  const Scalar dt_s = Scalar(1) / params.rate_hz;
  kneectl::PlantState<Scalar> x = config.initial_state;
  for (std::uint64_t k = 0; k < recorded; ++k) {
    kneectl_command cmd;
    const Scalar theta = x[kneectl::state_index::theta];
    if (kneectl_tick(&ctrl, theta, &cmd) != KNEECTL_OK) return false;
    if (!same_bits(theta, g_theta[k]) || cmd.mode != g_mode[k]) return false;
    stepper.advance(plant, x, kneectl::PlantInput<Scalar>{cmd.motor_torque_Nm, cmd.u_fes}, dt_s);
  }
  return true;
}

}  // namespace

extern "C" int kneectl_fw_main() {
  const kneectl::ClosedLoopConfig<Scalar> config{};
  if (!config.controller.validate().ok() || config.duration_ticks + 1 > max_ticks) {
    sh::write("config invalid\n");
    return 3;
  }
  static kneectl::ClosedLoop<Scalar> loop(config);
  static kneectl_fw::PaperFigures<Scalar> figures = kneectl_fw::PaperFigures<Scalar>::for_config(config);
  static kneectl_fw::TraceDigest trace;
  const kneectl::RunResult result = loop.run([](const kneectl::TickRecord<Scalar>& r) noexcept {
    figures.add(r);
    const kneectl::Command<Scalar>& c = r.command;
    trace.add(r.state[kneectl::state_index::theta], c.motor_torque_Nm, c.u_fes, c.current_mA,
              static_cast<std::uint32_t>(c.mode), c.status, static_cast<std::uint32_t>(c.fault));
    if (r.tick < max_ticks) {
      g_theta[r.tick] = r.state[kneectl::state_index::theta];
      g_mode[r.tick] = static_cast<std::uint8_t>(r.command.mode);
    }
  });
  figures.finish(result);

  const auto put = [](const char* s) noexcept { sh::write(s); };
  kneectl_fw::write_figures(figures, put);
  kneectl_fw::text::put_trace(put, trace);
  kneectl_fw::text::put_line_uint(put, "sizeof_controller_bytes", sizeof(kneectl::HybridController<Scalar>));
  kneectl_fw::text::put_line_uint(put, "sizeof_controller_state_bytes", sizeof(kneectl::ControllerState<Scalar>));
  kneectl_fw::text::put_line_uint(put, "sizeof_kneectl_controller_bytes", sizeof(kneectl_controller));
  if (result.status != kneectl::RunStatus::completed) return 3;
  const bool capi_ok = capi_run_matches(config, result.ticks_recorded);
  kneectl_fw::text::put_line_uint(put, "capi_matches_cpp", capi_ok ? 1u : 0u);
  return capi_ok ? 0 : 4;
}
