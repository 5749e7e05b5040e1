// knee_fit: learns a patient's knee from recorded trials (issue 21,
// docs/identification.md). The trials' recorded current and motor torque
// drive the model open loop; Ceres fits the --fit keys to the recorded angle.
//
//   knee_fit --config BASE.yaml --trial A.csv [--trial B.csv ...] --fit KEY[,KEY...]
//            [--validate C.csv ...] [--out patient.yaml] [--report-json R.json] [--max-iterations N]
//
// Exit codes: 0 fitted; 2 usage; 3 bad input (BASE, a trial, a key: one
// line naming the file and line or key; nothing written); 4 no convergence
// (the report is still written, --out is not).
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "config/config_loader.hpp"
#include "sim/fit.hpp"

namespace {

using namespace kneectl::cli;
constexpr const char* kProgram = "knee_fit";

void error_line(const std::string& message) { kneectl::cli::error_line(kProgram, message); }

// Whole or not at all: written beside the target, then renamed.
bool write_file(const std::string& path, const std::string& text, const char* option) {
  const std::string tmp = path + ".tmp";
  std::FILE* out = std::fopen(tmp.c_str(), "wb");
  if (out == nullptr) {
    error_line(std::string(option) + " " + path + ": cannot write: " + std::strerror(errno));
    return false;
  }
  const bool ok = std::fwrite(text.data(), 1, text.size(), out) == text.size();
  if (std::fclose(out) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    error_line(std::string(option) + " " + path + ": write failed: " + std::strerror(err));
    return false;
  }
  return true;
}

// Is the directory of `path` writable? Checked before the fit, so a bad
// --out or --report-json is a usage error before any work.
bool can_write(const std::string& path, const char* option) {
  const std::string probe = path + ".tmp";
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  if (f == nullptr) {
    error_line(std::string(option) + " " + path + ": cannot write: " + std::strerror(errno));
    return false;
  }
  std::fclose(f);
  std::remove(probe.c_str());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"knee_fit: fit a patient's knee model to recorded trials (docs/identification.md)"};
  kneectl::FitRequest request;
  std::vector<std::string> keys;
  std::string out_path, report_path;
  app.add_option("--config", request.config_path, "BASE scenario YAML: the start values and every key not fitted")
      ->required();
  app.add_option("--trial", request.trials, "a recorded trial CSV (t_s, theta_deg, current_mA, tau_motor_Nm); repeatable")
      ->required();
  app.add_option("--fit", keys, "config keys to fit, comma separated, e.g. plant.passive.d1,plant.muscle.strength")
      ->required()
      ->delimiter(',');
  app.add_option("--validate", request.validate, "a held-out trial CSV: its RMS is reported; repeatable");
  app.add_option("--out", out_path, "write the fitted patient as YAML (extends: BASE)");
  app.add_option("--report-json", report_path, "also write the report as JSON");
  app.add_option("--max-iterations", request.max_iterations,
                 "Levenberg-Marquardt iterations per stage (default 100); a fit stopped by the cap exits 4");
  if (const std::optional<int> stop = parse(app, kProgram, argc, argv)) return *stop;
  for (std::string& k : keys) {
    while (!k.empty() && k.back() == ' ') k.pop_back();
    while (!k.empty() && k.front() == ' ') k.erase(k.begin());
    if (!k.empty()) request.keys.push_back(k);
  }
  if ((!out_path.empty() && !can_write(out_path, "--out")) ||
      (!report_path.empty() && !can_write(report_path, "--report-json")))
    return kExitUsage;

  kneectl::FitReport report;
  if (const std::optional<int> stop = load_or_exit<kneectl::FitInputError>(
          kProgram, request.config_path, [&] { report = kneectl::fit(request); }))
    return *stop;

  const std::string text = kneectl::report_text(report);
  std::fputs(text.c_str(), stdout);
  int code = report.converged ? kExitOk : kExitRun;
  if (!report_path.empty() && !write_file(report_path, kneectl::report_json(report), "--report-json")) code = kExitRun;
  if (report.converged && !out_path.empty()) {
    if (!write_file(out_path, kneectl::patient_yaml(report, out_path), "--out")) code = kExitRun;
  }
  if (!report.converged) error_line(request.config_path + ": no convergence: " + report.termination);
  return std::fflush(stdout) == 0 ? code : kExitRun;
}
