// Fuzz target: the config loader's `--set key=value` overrides (issue 11),
// applied over a shipped config (config/paper.yaml unless the first line is
// `@fes_only` or `@sine_tracking`). The input is split into arguments at '\n',
// or at NUL bytes when it holds any (so values can hold newlines); each goes
// through kneectl::parse_override as knee_sim's --set does, and the ones it
// accepts are applied in order. ConfigError is the only allowed exception.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/config_loader.hpp"
#include "embedded_configs.hpp"
#include "fuzz_check.hpp"

namespace {
constexpr std::size_t kMaxArguments = 32;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view input(reinterpret_cast<const char*>(data), size);
  const char separator = input.find('\0') != std::string_view::npos ? '\0' : '\n';

  std::string_view base = kneectl_fuzz::paper_yaml;
  std::vector<kneectl::Override> overrides;
  bool first = true;
  while (!input.empty() && overrides.size() < kMaxArguments) {
    const std::size_t end = input.find(separator);
    const std::string_view argument = input.substr(0, end);
    input = end == std::string_view::npos ? std::string_view{} : input.substr(end + 1);
    if (first && argument == "@fes_only") base = kneectl_fuzz::fes_only_yaml;
    if (first && argument == "@sine_tracking") base = kneectl_fuzz::sine_tracking_yaml;
    first = false;
    const std::optional<kneectl::Override> o = kneectl::parse_override(argument);
    if (!o) continue;  // knee_sim rejects it as a usage error before loading
    // parse_override splits at the first '=' and keeps both sides whole.
    KNEECTL_FUZZ_CHECK(!o->key_path.empty());
    KNEECTL_FUZZ_CHECK(o->key_path.size() + 1 + o->value.size() == argument.size());
    KNEECTL_FUZZ_CHECK(argument.substr(0, o->key_path.size()) == o->key_path);
    KNEECTL_FUZZ_CHECK(argument[o->key_path.size()] == '=');
    overrides.push_back(*o);
  }

  try {
    // Named as a file in config/, so the short configs' `extends: paper.yaml` finds paper.yaml.
    const kneectl::Scenario s =
        kneectl::load_scenario_text(std::string(base), KNEECTL_FUZZ_CONFIG_DIR "/fuzz.yaml", overrides);
    KNEECTL_FUZZ_CHECK(s.loop.controller.validate().ok());
    KNEECTL_FUZZ_CHECK(s.rate_hz > 0.0 && s.duration_s > 0.0);
  } catch (const kneectl::ConfigError& e) {
    (void)e;
  }
  return 0;
}
