// From a loaded scenario's controller to the C API's kneectl_params and
// kneectl_options (Scalar float), for the patient parameter block
// (include/kneectl/params_blob.h, knee_sim --export-params). Everything the C
// API can run is carried; what it cannot express at all (simulation-only
// features) is refused, naming the config key, instead of silently dropped.
#pragma once

#include <optional>
#include <string>

#include "kneectl/kneectl.h"
#include "config/scenario_config.hpp"

namespace kneectl {

// On success fills `params` and `options` (every byte: there is no padding
// and nothing is left unset, so the blob of a config is always the same
// bytes) and returns nullopt; otherwise returns the reason, e.g.
// "controller.fatigue_source: plant ...".
[[nodiscard]] std::optional<std::string> to_c_params(const Scenario& scenario, kneectl_params& params,
                                                     kneectl_options& options);

}  // namespace kneectl
