// The controller alone, through the C API, for the flash/RAM report: no
// plant, no figures. The measured angle is a crude first-order lag of the
// commands so both actuators and the scheduler's paths run. Exit status 0
// when every tick returned KNEECTL_OK with finite commands and the PDT
// scheduler handed over to the motor at least once.
#include <cstdint>

#include "kneectl/kneectl.h"
#include "semihosting.hpp"

namespace {
namespace sh = kneectl_fw::semihosting;
kneectl_controller g_controller;  // caller-owned storage: .bss, no heap
}

extern "C" int kneectl_fw_main() {
  kneectl_params params;
  kneectl_default_params(&params);
  if (kneectl_init(&g_controller, &params) != KNEECTL_OK) return 3;
  float theta_rad = 0.0f;
  std::uint32_t motor_ticks = 0;
  kneectl_command cmd{};
  for (std::uint32_t k = 0; k <= 10000u; ++k) {
    if (kneectl_tick(&g_controller, theta_rad, &cmd) != KNEECTL_OK) return 4;
    if ((cmd.status & (KNEECTL_STATUS_MEASUREMENT_NOT_FINITE | KNEECTL_STATUS_OUTPUT_NOT_FINITE)) != 0u) return 5;
    if (cmd.mode == KNEECTL_MODE_MOTOR) ++motor_ticks;
    theta_rad += 0.01f * (cmd.motor_torque_Nm * 0.01f + cmd.u_fes * 2.0f - 0.2f * theta_rad);
  }
  sh::write(motor_ticks > 0 ? "ctrl_only ok\n" : "ctrl_only: the motor never took over\n");
  return motor_ticks > 0 ? 0 : 6;
}
