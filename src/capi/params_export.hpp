// From a loaded scenario's controller to the C API's kneectl_params (Scalar
// float), for the patient parameter block (include/kneectl/params_blob.h,
// knee_sim --export-params). Refuses what C API v1 cannot carry, naming the
// config key, instead of silently dropping it.
#pragma once

#include <optional>
#include <string>

#include "kneectl/kneectl.h"
#include "config/scenario_config.hpp"

namespace kneectl {

// On success fills `out` (every byte: padding is zero, so the blob of a
// config is always the same bytes) and returns nullopt; otherwise returns
// the reason, e.g. "controller.motor_pid.anti_windup: ...".
[[nodiscard]] std::optional<std::string> to_c_params(const Scenario& scenario, kneectl_params& out);

}  // namespace kneectl
