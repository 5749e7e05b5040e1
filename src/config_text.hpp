// Number formatting shared by the loader's messages (config_loader.cpp) and
// the key reference (config_reference.cpp).
#pragma once

#include <string>

namespace kneectl::config_text {

// Shortest round-trip text of v; whole numbers without an exponent (1000000, not 1e+06).
[[nodiscard]] std::string number_text(double v);

}  // namespace kneectl::config_text
