// What the tests of the apps (knee_sim, knee_sweep, knee_tune, knee_fit)
// share: the paths their targets define (KNEECTL_SOURCE_DIR,
// CLI_TEST_WORK_DIR), running an app under a kill timer, writing an input
// file, and reading numbers and lines back.
#pragma once

#include <charconv>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "process.hpp"

namespace kneectl::test {

inline const std::filesystem::path kSource = KNEECTL_SOURCE_DIR;
inline const std::filesystem::path kWork = CLI_TEST_WORK_DIR;
inline const std::string kPaper = (kSource / "config" / "paper.yaml").string();

// Runs `program args...`; it is killed after kill_after_s, so a hang fails its
// test instead of hanging the suite (far above any real run: not a timing check).
inline ProcessResult run_app(const std::string& program, const std::vector<std::string>& args,
                             double kill_after_s = 300.0) {
  std::vector<std::string> argv{program};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv, kill_after_s);
}

// Writes `text` to kWork/name (byte for byte) and returns its path.
inline std::string write_work_file(const std::string& name, const std::string& text) {
  std::filesystem::create_directories(kWork);
  const std::string path = (kWork / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

inline std::size_t count_lines(const std::string& s) {
  std::size_t n = 0;
  for (const char c : s) n += c == '\n' ? 1 : 0;
  return n;
}

// The number `text` starts with; NaN when it does not start with one.
inline double parse_double(const std::string& text) {
  double v = std::numeric_limits<double>::quiet_NaN();
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}

}  // namespace kneectl::test
