// Measurement builds only (KNEECTL_FW_MEASURE_SUPERVISOR): the safety
// supervisor's part of a tick run on its own, on a shadow state, with the
// tick's own sample and command, so that its instruction count can be told
// apart from the controller's (inside kneectl_tick_sample() the two are one
// inlined function). It drives nothing.
#pragma once

#include "kneectl/kneectl.h"

namespace kneectl_fw {
void supervisor_probe_init(const kneectl_params& params) noexcept;
void supervisor_probe(const kneectl_sample& sample, const kneectl_command& command) noexcept;
}  // namespace kneectl_fw
