// See supervisor_probe.hpp. The same calls, in the same order, as
// HybridController::tick_impl makes on its SafetySupervisor: check_sample,
// check_estimate, then limit (or safe_output while faulted).
#include "supervisor_probe.hpp"

#include <new>

#include "kneectl/kneectl_fields.hpp"
#include "kneectl/safety_supervisor.hpp"

namespace kneectl_fw {
namespace {

alignas(kneectl::SafetySupervisor<float>) unsigned char g_storage[sizeof(kneectl::SafetySupervisor<float>)];
kneectl::SafetySupervisor<float>* g_supervisor = nullptr;
kneectl::SafetyState<float> g_state{};
volatile float g_sink = 0.0f;

}  // namespace

void supervisor_probe_init(const kneectl_params& p) noexcept {
  kneectl::SafetyConfig<float> c{};
  kneectl::c_fields::from_c(p.safety, c);  // kneectl.h's list of the safety fields
  const kneectl::StimulatorParams<float> st{p.stimulator.threshold_current_mA, p.stimulator.saturation_current_mA};
  g_supervisor = ::new (static_cast<void*>(g_storage)) kneectl::SafetySupervisor<float>(c, st, 1.0f / p.rate_hz);
  g_state = kneectl::SafetyState<float>{};
}

[[gnu::noinline]] void supervisor_probe(const kneectl_sample& in, const kneectl_command& cmd) noexcept {
  if (g_supervisor == nullptr) return;
  const kneectl::SafetySupervisor<float>& sup = *g_supervisor;
  const kneectl::SensorSample<float> s = kneectl::c_fields::from_c(in);  // as kneectl_tick_sample reads it
  std::uint32_t bits = sup.check_sample(g_state, s, cmd.tick);
  sup.check_estimate(g_state, cmd.fatigue_estimate, cmd.tick);
  const kneectl::SafeOutput<float> out =
      g_state.faulted() ? sup.safe_output(g_state)
                        : sup.limit(g_state, cmd.motor_torque_Nm, cmd.u_fes, in.theta_rad,
                                    kneectl::SafetySupervisor<float>::elapsed_ticks(s), cmd.tick);
  bits |= out.status;
  g_sink = out.motor_torque_Nm + out.current_mA + static_cast<float>(bits);
}

}  // namespace kneectl_fw
