// See capi_plant_helper.h.
#include "capi_plant_helper.h"

#include "kneectl/closed_loop.hpp"

namespace {

using Scalar = float;

const kneectl::ClosedLoopConfig<Scalar>& scenario() {
  static const kneectl::ClosedLoopConfig<Scalar> config{};
  return config;
}

kneectl::PlantState<Scalar> g_state = scenario().initial_state;

}  // namespace

extern "C" {

uint64_t capi_helper_duration_ticks(void) { return scenario().duration_ticks; }

void capi_helper_plant_reset(void) { g_state = scenario().initial_state; }

float capi_helper_plant_theta_rad(void) { return g_state[kneectl::state_index::theta]; }

float capi_helper_plant_fatigue(void) { return kneectl::fatigue_of(g_state); }

void capi_helper_plant_advance(float motor_torque_Nm, float u_fes) {
  static const kneectl::KneePlant<Scalar> plant(scenario().plant);
  const kneectl::Rk4Stepper<Scalar> stepper{scenario().substeps};
  const Scalar dt_s = Scalar(1) / scenario().controller.rate_hz;  // as ClosedLoop::run
  stepper.advance(plant, g_state, kneectl::PlantInput<Scalar>{motor_torque_Nm, u_fes}, dt_s);
}

size_t capi_helper_reference_run(capi_helper_record* out, size_t capacity) {
  kneectl::ClosedLoop<Scalar> loop(scenario());
  size_t n = 0;
  bool overflow = false;
  const kneectl::RunResult result = loop.run([&](const kneectl::TickRecord<Scalar>& r) {
    if (n >= capacity) {
      overflow = true;
      return;
    }
    out[n++] = capi_helper_record{r.state[kneectl::state_index::theta], r.command.motor_torque_Nm, r.command.u_fes,
                                  r.command.fatigue_estimate, static_cast<uint32_t>(r.command.mode),
                                  r.command.status};
  });
  if (overflow || result.status != kneectl::RunStatus::completed) return 0;
  return n;
}

}  // extern "C"
