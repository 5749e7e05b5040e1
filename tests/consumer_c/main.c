/* A downstream C11 program on the installed C API (kneectl/kneectl.h): the
 * paper's default parameters, 100 ticks with the knee down. Built against an
 * installed prefix by tests/package_test.cmake, through find_package
 * (CMakeLists.txt here) and through pkg-config, static and shared. */
#include <stdio.h>
#include <string.h>

#include "kneectl/kneectl.h"

int main(void) {
  kneectl_params params;
  kneectl_controller ctrl;
  memset(&ctrl, 0, sizeof ctrl); /* storage starts zeroed (kneectl.h, kneectl_init) */
  kneectl_command cmd;
  int k;

  kneectl_default_params(&params);
  if (kneectl_init(&ctrl, &params) != KNEECTL_OK) {
    puts("kneectl_init failed");
    return 1;
  }
  for (k = 0; k < 100; ++k) {
    if (kneectl_tick(&ctrl, 0.0f, &cmd) != KNEECTL_OK) {
      puts("kneectl_tick failed");
      return 1;
    }
  }
  /* The reference is ramping up and the knee is down: FES must be pushing. */
  if (cmd.mode != KNEECTL_MODE_FES || !(cmd.u_fes > 0.0f)) {
    puts("unexpected command");
    return 1;
  }
  puts("ok");
  return 0;
}
