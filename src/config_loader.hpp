// Loads a Scenario from a YAML file (spec §7) with strict, typed checking:
// unknown keys are errors (with the nearest valid key suggested), every value
// is parsed into its type and range-checked, and a failure is one line that
// names the file, the key path, the line where known and what was expected.
// Range rules that belong to the core's parameter aggregates are checked by
// their validate() methods, so they live in one place. Not real-time code:
// it allocates and throws.
#pragma once

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "scenario_config.hpp"

namespace kneectl {

// Every configuration problem. what() is the one formatted line, e.g.
// `paper.yaml:14: controller.fes_pid.kp: expected a finite number, got "abc"`.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string key_path, std::size_t line, std::string problem,
              bool from_override = false);

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] const std::string& key_path() const noexcept { return key_path_; }  // empty for file problems
  [[nodiscard]] std::size_t line() const noexcept { return line_; }  // 1-based; 0 when unknown
  [[nodiscard]] const std::string& problem() const noexcept { return problem_; }

 private:
  std::string file_;
  std::string key_path_;
  std::size_t line_;
  std::string problem_;
};

// One `--set dotted.key=value`; the value is read as a YAML scalar.
struct Override {
  std::string key_path;
  std::string value;
};

// Splits `dotted.key=value` at the first '='. nullopt when there is no '=' or
// the key is empty or holds characters no key path has (a usage error).
[[nodiscard]] std::optional<Override> parse_override(std::string_view argument);

struct LoaderLimits {
  std::size_t max_file_bytes = std::size_t{1} << 20;  // 1 MiB: paper.yaml is ~4 kB
  std::size_t max_override_bytes = 4096;
};

// Reads, parses and validates `path`, then applies `overrides` in order
// (later ones win) through the same parsing and validation. Throws ConfigError.
[[nodiscard]] Scenario load_scenario(const std::string& path, const std::vector<Override>& overrides = {},
                                     const LoaderLimits& limits = {});

// Same, from YAML text already in memory; `source_name` is used in messages.
[[nodiscard]] Scenario load_scenario_text(const std::string& text, const std::string& source_name,
                                          const std::vector<Override>& overrides = {},
                                          const LoaderLimits& limits = {});

// Every valid leaf key path, in schema order (for docs, tests and suggestions).
[[nodiscard]] const std::vector<std::string_view>& config_key_paths();

// Levenshtein distance, used for "did you mean".
[[nodiscard]] std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace kneectl
