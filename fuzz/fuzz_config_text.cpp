// Fuzz target: the config loader on a whole file's text (issue 11).
// kneectl::ConfigError is the loader's one way to reject a file; any other
// exception escaping, a crash, a sanitizer report or a hang is a finding. A
// file the loader accepts must hold a controller the core accepts.
#include <cstdlib>
#include <string>

#include "config/config_loader.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const kneectl::Scenario s = kneectl::load_scenario_text(text, "fuzz.yaml");
    KNEECTL_FUZZ_CHECK(s.loop.controller.validate().ok());
    KNEECTL_FUZZ_CHECK(s.rate_hz > 0.0 && s.duration_s > 0.0);
  } catch (const kneectl::ConfigError& e) {
    // One line (config_loader.hpp), naming the source. F-loader-1, a key
    // holding a line break echoed raw, is fixed: the whole line is checked.
    const std::string what = e.what();
    KNEECTL_FUZZ_CHECK(what.rfind("fuzz.yaml", 0) == 0);
    KNEECTL_FUZZ_CHECK(e.problem().find('\n') == std::string::npos);
    KNEECTL_FUZZ_CHECK(what.find('\n') == std::string::npos);
  }
  return 0;
}
