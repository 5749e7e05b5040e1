// knee_sim: runs one closed-loop scenario (spec §6, §7) and writes the CSV to
// stdout, a summary to stderr and optionally the summary as JSON.
//
// Exit codes: 0 success; 2 usage (bad options, bad --set syntax, an
// integrator not built, an unwritable --summary-json); 3 configuration
// (anything the loader rejects); 4 the run failed (non-finite state,
// integrator failure, CSV write error). Everything that can fail with 2 or 3
// is checked before the first CSV byte is written, so those leave stdout empty.
// Loader warnings (deprecated key names) are one stderr line each, before the run.
// --export-params FILE writes the controller's patient parameter block
// (include/kneectl/params_blob.h) instead of running: nothing on stdout, and
// FILE appears whole or not at all (written beside it, then renamed).
#include <CLI/CLI.hpp>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "config/config_loader.hpp"
#include "sim/csv_writer.hpp"
#include "kneectl/closed_loop.hpp"
#include "kneectl/params_blob.h"
#include "capi/params_export.hpp"
#include "sim/run_metrics.hpp"
#include "sim/run_scenario.hpp"
#include "config/scenario_config.hpp"

namespace {

using namespace kneectl::cli;
constexpr const char* kProgram = "knee_sim";

void error_line(const std::string& message) { kneectl::cli::error_line(kProgram, message); }

std::string describe_scenario(const kneectl::Scenario& s) {
  std::string out = "knee_sim: " + s.source + ": " + kneectl::to_string(s.integrator);
  if (s.integrator == kneectl::Integrator::rk4) out += " (" + std::to_string(s.loop.substeps) + " substeps)";
  if (s.integrator == kneectl::Integrator::rk4_adaptive) out += " (error-controlled substeps, batched kernel)";
  if (s.integrator == kneectl::Integrator::cvode) {
    std::array<char, 64> tol{};
    std::snprintf(tol.data(), tol.size(), " (rtol %g, atol %g)", s.cvode_rtol, s.cvode_atol);
    out += tol.data();
    if (s.cvode_max_steps) out.insert(out.size() - 1, ", max_steps " + std::to_string(*s.cvode_max_steps));
  }
  out += ", scheduler " + std::string(kneectl::to_string(s.loop.controller.scheduler.type)) + ", reference " +
         kneectl::to_string(s.loop.controller.reference.type) + ", " +
         std::to_string(s.loop.duration_ticks + 1) + " ticks\n";
  return out;
}

// --export-params: the blob of the scenario's controller, written atomically.
int export_params(const kneectl::Scenario& scenario, const std::string& config_path, const std::string& path) {
  kneectl_params params;
  kneectl_options options;
  if (const std::optional<std::string> why = kneectl::to_c_params(scenario, params, options)) {
    error_line(config_path + ": --export-params: " + *why);
    return kExitConfig;
  }
  unsigned char blob[KNEECTL_PARAMS_BLOB_SIZE];
  std::size_t written = 0;
  const kneectl_blob_error e = kneectl_params_blob_write(&params, &options, blob, sizeof blob, &written);
  if (e != KNEECTL_BLOB_OK) {
    error_line(config_path + ": --export-params: " + kneectl_blob_error_name(e));
    return kExitConfig;
  }
  const std::string tmp = path + ".tmp";
  std::FILE* out = std::fopen(tmp.c_str(), "wb");
  if (out == nullptr) {
    error_line("--export-params " + path + ": cannot write: " + std::strerror(errno));
    return kExitUsage;
  }
  const bool ok = std::fwrite(blob, 1, written, out) == written;
  if (std::fclose(out) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    error_line("--export-params " + path + ": write failed: " + std::strerror(err));
    return kExitUsage;
  }
  std::fprintf(stderr, "knee_sim: %s: parameter block written to %s (%zu bytes, format %u, API %u)\n",
               config_path.c_str(), path.c_str(), written, KNEECTL_PARAMS_BLOB_FORMAT_VERSION, KNEECTL_API_VERSION);
  return kExitOk;
}

// CVODE's work over the whole run (accumulated across the per-tick re-inits).
std::string cvode_stats_text(const kneectl::CvodeStats& st) {
  return "cvode: " + std::to_string(st.steps) + " steps, " + std::to_string(st.rhs_evals) + " RHS evaluations, " +
         std::to_string(st.jac_evals) + " Jacobian evaluations, " + std::to_string(st.linear_setups) +
         " linear-solver setups, " + std::to_string(st.error_test_failures) + " error-test failures, " +
         std::to_string(st.nonlinear_iterations) + " Newton iterations, " +
         std::to_string(st.nonlinear_conv_failures) + " Newton convergence failures, " +
         std::to_string(st.reinits) + " re-inits\n";
}

// Adds "cvode": {...} as the last member of the summary's JSON object.
void append_cvode_stats_json(std::string& json, const kneectl::CvodeStats& st) {
  const std::size_t close = json.rfind('}');
  if (close == std::string::npos) return;
  std::size_t end = close;
  while (end > 0 && (json[end - 1] == '\n' || json[end - 1] == ' ')) --end;
  const auto member = [](const char* key, std::int64_t v) { return std::string("\"") + key + "\": " + std::to_string(v); };
  const std::string obj = ",\n  \"cvode\": {" + member("steps", st.steps) + ", " + member("rhs_evals", st.rhs_evals) +
                          ", " + member("jac_evals", st.jac_evals) + ", " + member("linear_setups", st.linear_setups) +
                          ", " + member("error_test_failures", st.error_test_failures) + ", " +
                          member("nonlinear_iterations", st.nonlinear_iterations) + ", " +
                          member("nonlinear_conv_failures", st.nonlinear_conv_failures) + ", " +
                          member("reinits", st.reinits) + "}\n";
  json.replace(end, close - end, obj);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"knee_sim: simulate the hybrid FES + motor knee controller; CSV on stdout, summary on stderr"};
  std::string config_path;
  std::vector<std::string> sets;
  std::string integrator;
  std::string summary_json_path;
  std::optional<double> settle_s;
  std::string export_params_path;
  bool print_reference = false;
  std::uint64_t decimate = 1;
  app.add_option("--config", config_path, "scenario YAML file (see config/paper.yaml, docs/config.md)");
  app.add_flag("--print-config-reference", print_reference,
               "print the config key reference (docs/config.md) as Markdown and exit");
  app.add_option("--set", sets, "override one config value, e.g. controller.scheduler.type=fes_only (repeatable)")
      ->allow_extra_args(false);
  app.add_option("--integrator", integrator, "override simulation.integrator")
      ->check(CLI::IsMember({"rk4", "cvode", "rk4-adaptive"}));
  app.add_option("--summary-json", summary_json_path, "also write the summary as JSON to this file");
  app.add_option("--settle-s", settle_s,
                 "report max |error| also for t >= this (default: the end of the reference's ramp; 0 for a sine)")
      ->check(CLI::Validator(
          [](std::string& text) {
            double v = 0.0;
            const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
            const bool ok = r.ec == std::errc() && r.ptr == text.data() + text.size() && std::isfinite(v) && v >= 0.0;
            return ok ? std::string() : "expected a finite number of seconds >= 0, got \"" + text + "\"";
          },
          "SECONDS"));
  app.add_option("--export-params", export_params_path,
                 "write the controller's patient parameter block (params_blob.h) to this file and exit, no run");
  app.add_option("--decimate", decimate, "write every N-th tick's row (and the last); the summary still uses every tick")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1'000'000'000}));
  if (const std::optional<int> stop = parse(app, kProgram, argc, argv)) return *stop;

  if (print_reference) {
    const std::string reference = kneectl::config_reference_markdown();
    const bool written = std::fwrite(reference.data(), 1, reference.size(), stdout) == reference.size();
    return std::fflush(stdout) == 0 && written ? kExitOk : kExitRun;
  }
  if (config_path.empty()) {
    error_line("--config is required (see --help)");
    return kExitUsage;
  }

  std::optional<std::vector<kneectl::Override>> overrides = parse_sets(kProgram, sets);
  if (!overrides) return kExitUsage;
  if (!integrator.empty()) overrides->push_back({"simulation.integrator", integrator});

  kneectl::Scenario scenario;
  if (const std::optional<int> stop = load_or_exit(kProgram, config_path, [&] {
        scenario = kneectl::load_scenario(config_path, *overrides);
      }))
    return *stop;

  if (!export_params_path.empty()) {
    for (const std::string& w : scenario.warnings) error_line("warning: " + w);
    return export_params(scenario, config_path, export_params_path);
  }

  if (scenario.integrator == kneectl::Integrator::cvode && !kneectl::cvode_built()) {
    error_line(config_path + ": simulation.integrator: cvode integrator not built into this knee_sim; use rk4");
    return kExitUsage;
  }
  std::optional<kneectl::ScenarioRunner> runner;
  try {
    runner.emplace(scenario);
  } catch (const std::exception& e) {
    error_line(config_path + ": simulation.cvode: " + e.what());
    return kExitConfig;
  }

  std::FILE* summary_json = nullptr;
  if (!summary_json_path.empty()) {
    summary_json = open_output(kProgram, "--summary-json", summary_json_path);
    if (summary_json == nullptr) return kExitUsage;
  }

  // Every 2 and 3 has been ruled out: a bad input stays one line.
  for (const std::string& w : scenario.warnings) error_line("warning: " + w);

  // From here on stdout receives the CSV.
  kneectl::RunMetrics metrics({settle_s.value_or(scenario.reference_settled_s()), 30.0});
  kneectl::RunOutcome outcome;
  {
    kneectl::CsvWriter csv(stdout);
    csv.write_header();
    // CSV rows and metrics from the same values. --decimate N: the CSV keeps
    // ticks 0, N, 2N, ... and the last; the metrics see every tick.
    const std::uint64_t last = scenario.loop.duration_ticks;
    outcome = runner->run([&csv, &metrics, decimate, last](const kneectl::TickRecord<double>& record) {
      const kneectl::CsvRow row = kneectl::make_csv_row(record);
      if (record.tick % decimate == 0 || record.tick == last) csv.write_row(row);
      metrics.add(row, record.tick, (record.command.status & kneectl::status::mode_changed) != 0);
    });
    if (!csv.flush()) {
      error_line("cannot write the CSV to stdout: " + std::string(std::strerror(errno)));
      if (summary_json != nullptr) std::fclose(summary_json);
      return kExitRun;
    }
  }

  const kneectl::RunSummary summary = metrics.summary();
  const double rate = scenario.rate_hz;
  const kneectl::RunResult& result = outcome.result;
  const std::string& integrator_failure = outcome.integrator_failure;
  const char* status = kneectl::status_name(result.status);
  int exit_code = kExitOk;
  if (result.status == kneectl::RunStatus::non_finite_state) {
    exit_code = kExitRun;
    error_line(config_path + ": simulation failed: the plant state is not finite at tick " +
               std::to_string(result.failed_tick) + " (t = " +
               shortest(static_cast<double>(result.failed_tick) / rate) + " s)");
  } else if (result.status == kneectl::RunStatus::integrator_failed) {
    exit_code = kExitRun;
    error_line(config_path + ": simulation failed: the " + kneectl::to_string(scenario.integrator) +
               " integrator could not reach tick " + std::to_string(result.failed_tick) +
               (integrator_failure.empty() ? "" : ": " + integrator_failure));
  } else {
    std::fputs(describe_scenario(scenario).c_str(), stderr);
    std::fputs(kneectl::format_summary_text(summary).c_str(), stderr);
    if (const std::optional<kneectl::CvodeStats> st = runner->cvode_stats()) std::fputs(cvode_stats_text(*st).c_str(), stderr);
  }

  if (summary_json != nullptr) {
    std::string json = kneectl::format_summary_json(summary, status);
    if (const std::optional<kneectl::CvodeStats> st = runner->cvode_stats()) append_cvode_stats_json(json, *st);
    const bool written = std::fwrite(json.data(), 1, json.size(), summary_json) == json.size();
    if (std::fclose(summary_json) != 0 || !written) {
      error_line("--summary-json " + summary_json_path + ": write failed");
      if (exit_code == kExitOk) exit_code = kExitRun;
    }
  }
  return exit_code;
}
