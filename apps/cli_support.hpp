// What the apps share on the command line: the exit codes of the README, the
// one-line error rule, opening an output file, the shortest number text, parsing with --help and
// --version, the --set values, and turning a load's exception into its line.
#pragma once

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/config_loader.hpp"
#include "config/text_format.hpp"

#ifndef KNEECTL_VERSION
#define KNEECTL_VERSION "unknown"
#endif

namespace kneectl::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitConfig = 3;
inline constexpr int kExitRun = 4;

// "program: message" as one line on stderr, whatever the message holds.
inline void error_line(std::string_view program, const std::string& message) {
  std::string line(program);
  line += ": ";
  for (const char c : message) line += (c == '\n' || c == '\r') ? ' ' : c;
  line += '\n';
  std::fputs(line.c_str(), stderr);
}

// Opens an option's output file for writing; nullptr after the error line
// ("--option PATH: cannot write: reason").
inline std::FILE* open_output(std::string_view program, std::string_view option, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) error_line(program, std::string(option) + " " + path + ": cannot write: " + std::strerror(errno));
  return f;
}

// The shortest text that reads back to the same double (t = 0.01 s, not
// 0.010000; printed gains reproduce their cost exactly).
inline std::string shortest(double v) { return shortest_text(v); }

// Parses the command line, with --version as "<program> <version>". Returns
// the exit code when the program is to stop here: 0 after --help or
// --version, kExitUsage after a bad option (one line, "... (see --help)").
inline std::optional<int> parse(CLI::App& app, std::string_view program, int argc, char** argv) {
  app.set_version_flag("--version", std::string(program) + " " + KNEECTL_VERSION);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);  // --help, --version
    error_line(program, std::string(e.what()) + " (see --help)");
    return kExitUsage;
  }
  return std::nullopt;
}

// The --set values as loader overrides; empty after the error line for the
// first one that is not dotted.key=value.
inline std::optional<std::vector<Override>> parse_sets(std::string_view program, const std::vector<std::string>& sets) {
  std::vector<Override> overrides;
  for (const std::string& s : sets) {
    const std::optional<Override> o = parse_override(s);
    if (!o) {
      error_line(program, "--set \"" + s + "\": expected dotted.key=value, e.g. controller.fes_pid.kp=1.87");
      return std::nullopt;
    }
    overrides.push_back(*o);
  }
  return overrides;
}

// Runs `load`. An exception becomes one error line and kExitConfig: a
// ConfigError or one of `Errors` (which name their file and line
// themselves) as its message, anything else as "CONFIG: cannot load: ...".
template <typename... Errors, typename Load>
std::optional<int> load_or_exit(std::string_view program, const std::string& config_path, Load&& load) {
  try {
    load();
    return std::nullopt;
  } catch (const std::exception& e) {
    const bool named = dynamic_cast<const ConfigError*>(&e) != nullptr ||
                       (... || (dynamic_cast<const Errors*>(&e) != nullptr));
    error_line(program, named ? std::string(e.what()) : config_path + ": cannot load: " + e.what());
    return kExitConfig;
  }
}

}  // namespace kneectl::cli
