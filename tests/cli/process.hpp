// Runs a program with posix_spawn and captures stdout, stderr and the exit
// code separately (both pipes drained with poll, so large CSVs cannot block).
#pragma once

#include <string>
#include <vector>

namespace kneectl::test {

struct ProcessResult {
  int exit_code = -1;  // -1 when killed by a signal
  int signal = 0;
  std::string out;
  std::string err;
  double wall_s = 0.0;
};

// argv[0] is the program path. Environment is inherited.
ProcessResult run_process(const std::vector<std::string>& argv);

}  // namespace kneectl::test
