#include <kneectl/core.hpp>

#include <cstdio>

int main() {
  kneectl::HybridController<float> controller(kneectl::ControllerConfig<float>{});
  kneectl::Command<float> cmd{};
  for (int k = 0; k < 100; ++k) cmd = controller.tick(0.0f);
  // The reference is ramping up and the knee is down: FES must be pushing.
  if (cmd.mode != kneectl::Mode::fes || !(cmd.u_fes > 0.0f)) {
    std::puts("unexpected command");
    return 1;
  }
  std::puts("ok");
  return 0;
}
