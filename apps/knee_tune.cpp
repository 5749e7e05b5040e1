// knee_tune: tunes one PID loop's gains the paper's way (minimise ∫e² dt,
// Ghajari et al. 2022 eq 9, 11) with the other actuator off, and prints the
// gains as YAML on stdout (docs/tuning.md). Progress goes to stderr.
//
// Exit codes, as knee_sim's: 0 success; 2 usage (bad options, bad --set
// syntax, a bad --window-s); 3 configuration (anything the loader rejects);
// 4 no gains, not even the start's, give a clean run. A 2 or 3 is one line
// on stderr and nothing on stdout.
#include <CLI/CLI.hpp>

#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "cli_support.hpp"
#include "config/config_loader.hpp"
#include "config/scenario_config.hpp"
#include "sim/tuning.hpp"

namespace {

using namespace kneectl::cli;
constexpr const char* kProgram = "knee_tune";

void error_line(const std::string& message) { kneectl::cli::error_line(kProgram, message); }

std::optional<double> parse_number(std::string_view text) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const std::from_chars_result r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc{} || r.ptr != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

// "A:B" with 0 <= A < B, in seconds.
std::optional<kneectl::TuneWindow> parse_window(std::string_view text) {
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) return std::nullopt;
  const std::optional<double> a = parse_number(text.substr(0, colon));
  const std::optional<double> b = parse_number(text.substr(colon + 1));
  if (!a || !b || !(*a >= 0.0 && *a < *b)) return std::nullopt;
  return kneectl::TuneWindow{*a, *b};
}

std::string gains_text(const kneectl::PidGains<double>& g) {
  return "kp " + shortest(g.kp) + ", ki " + shortest(g.ki) + ", kd " + shortest(g.kd);
}

std::string cost_text(const kneectl::Evaluation& ev, kneectl::TuneCost cost) {
  std::string out = shortest(ev.cost) + " " + kneectl::cost_unit(cost);
  if (!ev.ok) out += " (" + ev.failure + ")";
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"knee_tune: tune one loop's PID gains (minimise the error integral, the other actuator off); "
               "YAML on stdout, progress on stderr"};
  std::string config_path;
  std::string loop_name;
  std::string cost_name = "ise";
  std::string window_text;
  std::vector<std::string> sets;
  std::uint32_t max_evaluations = kneectl::TuneOptions{}.max_evaluations;
  bool quiet = false;
  bool as_configured_run = false;
  app.add_option("--config", config_path, "scenario YAML file (see config/paper.yaml, docs/config.md)");
  app.add_option("--loop", loop_name, "the loop to tune: motor (scheduler motor_only) or fes (scheduler fes_only)");
  app.add_option("--cost", cost_name, "ise (the paper's, default), iae or itae");
  app.add_option("--window-s", window_text, "score the ticks with A <= t < B, e.g. 5:100 (default: the whole run)");
  app.add_option("--set", sets, "override one config value before tuning, e.g. controller.fes_pid.kp=1.87 (repeatable)")
      ->allow_extra_args(false);
  app.add_option("--max-evals", max_evaluations, "search evaluations (runs) after the start's (default 600)");
  app.add_flag("--quiet", quiet, "no progress lines on stderr");
  app.add_flag("--as-configured", as_configured_run,
               "score the loop in the run as configured (its own scheduler, hand-overs included) instead of with "
               "the other actuator off (not the paper's method)");
  if (const std::optional<int> stop = parse(app, kProgram, argc, argv)) return *stop;

  kneectl::TuneOptions options{};
  options.max_evaluations = max_evaluations;
  if (config_path.empty()) {
    error_line("--config is required (see --help)");
    return kExitUsage;
  }
  if (const std::optional<kneectl::TuneLoop> loop = kneectl::tune_loop_named(loop_name)) {
    options.loop = *loop;
  } else {
    error_line(loop_name.empty() ? "--loop is required: motor or fes (see --help)"
                                 : "--loop \"" + loop_name + "\": expected motor or fes");
    return kExitUsage;
  }
  if (const std::optional<kneectl::TuneCost> cost = kneectl::tune_cost_named(cost_name)) {
    options.cost = *cost;
  } else {
    error_line("--cost \"" + cost_name + "\": expected ise, iae or itae");
    return kExitUsage;
  }
  if (!window_text.empty()) {
    const std::optional<kneectl::TuneWindow> w = parse_window(window_text);
    if (!w) {
      error_line("--window-s \"" + window_text + "\": expected A:B in seconds with 0 <= A < B, e.g. 5:100");
      return kExitUsage;
    }
    options.window = *w;
  }

  const std::optional<std::vector<kneectl::Override>> parsed_sets = parse_sets(kProgram, sets);
  if (!parsed_sets) return kExitUsage;
  const std::vector<kneectl::Override>& overrides = *parsed_sets;
  // One loop at a time: the other actuator stays off (after the --set values, so it wins).
  std::vector<kneectl::Override> tuning_overrides = overrides;
  const std::string scheduler_set = std::string("controller.scheduler.type=") + kneectl::scheduler_for(options.loop);
  if (!as_configured_run) tuning_overrides.push_back(*kneectl::parse_override(scheduler_set));

  kneectl::Scenario scenario;
  kneectl::Scenario as_configured;  // the config's own scheduler, for the hybrid check
  if (const std::optional<int> stop = load_or_exit(kProgram, config_path, [&] {
        scenario = kneectl::load_scenario(config_path, tuning_overrides);
        as_configured = kneectl::load_scenario(config_path, overrides);
      }))
    return *stop;
  if (!window_text.empty() && !(options.window.start_s < scenario.duration_s)) {
    error_line("--window-s \"" + window_text + "\": starts at or after the end of the run (simulation.duration_s = " +
               shortest(scenario.duration_s) + ")");
    return kExitUsage;
  }

  for (const std::string& w : scenario.warnings) error_line("warning: " + w);
  if (scenario.integrator != kneectl::Integrator::rk4)
    error_line("warning: simulation.integrator " + std::string(kneectl::to_string(scenario.integrator)) +
               ": knee_tune scores every run with rk4 (" + std::to_string(scenario.loop.substeps) + " substeps)");

  const kneectl::TuneWindow& window = options.window;
  const std::string window_desc =
      "t in [" + shortest(window.start_s) + ", " + (std::isinf(window.end_s) ? std::string("end") : shortest(window.end_s)) + ")";
  if (!quiet)
    std::fputs(("knee_tune: " + config_path + ": " + kneectl::to_string(options.loop) + " loop, scheduler " +
                kneectl::to_string(scenario.loop.controller.scheduler.type) + ", cost " + cost_name + " over " + window_desc + ", up to " +
                std::to_string(options.max_evaluations) + " evaluations, BOBYQA\n")
                   .c_str(),
               stderr);

  const auto t0 = std::chrono::steady_clock::now();
  const auto progress = [&](const kneectl::TuneProgress& p) {
    if (quiet || !(p.improved || p.evaluation % 50 == 0)) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::array<char, 64> head{};
    std::snprintf(head.data(), head.size(), "knee_tune: [%4u %6.2f s] ", static_cast<unsigned>(p.evaluation), s);
    std::fputs((std::string(head.data()) + gains_text(p.gains) + ": cost " + shortest(p.cost) +
                (p.improved ? "  (best)" : ", best " + shortest(p.best_cost)) + "\n")
                   .c_str(),
               stderr);
  };

  kneectl::TuneResult result;
  try {
    result = kneectl::tune_loop(scenario, options, progress);
  } catch (const std::exception& e) {
    error_line(std::string("tuning failed: ") + e.what());
    return kExitRun;
  }
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!quiet)
    std::fputs(("knee_tune: " + std::to_string(result.evaluations) + " evaluations in " + shortest(std::round(elapsed_s * 100) / 100) +
                " s, " + result.stop_reason + "\n")
                   .c_str(),
               stderr);
  if (!result.after.ok) {
    error_line(config_path + ": no gains tried give a clean run; at the start: " +
               cost_text(result.before, options.cost));
    return kExitRun;
  }

  // The search never sees the hand-overs: the gains are also scored in the
  // run as configured (its own scheduler), and a fault there is said loudly.
  const kneectl::SchedulerType configured_scheduler = as_configured.loop.controller.scheduler.type;
  const bool check_hybrid = configured_scheduler != scenario.loop.controller.scheduler.type;
  kneectl::Evaluation hybrid_before, hybrid_after;
  if (check_hybrid) {
    hybrid_before = kneectl::evaluate_gains(as_configured, options.loop, result.start, options.cost, options.window);
    hybrid_after = kneectl::evaluate_gains(as_configured, options.loop, result.best, options.cost, options.window);
    if (!hybrid_after.ok)
      error_line("warning: with the tuned gains the run as configured (scheduler " +
                 std::string(kneectl::to_string(configured_scheduler)) + ") fails: " + hybrid_after.failure +
                 (hybrid_before.ok ? "; the start gains run cleanly" : ""));
  }

  // stdout: a YAML mapping that a config or --set takes back, then the figures as comments.
  const char* pid = options.loop == kneectl::TuneLoop::motor ? "motor_pid" : "fes_pid";
  const kneectl::PidGains<double>& g = result.best;
  const kneectl::RunSummary& b = result.before.summary;
  const kneectl::RunSummary& a = result.after.summary;
  std::string out;
  out += "controller:\n";
  out += std::string("  ") + pid + ":\n";
  out += "    kp: " + shortest(g.kp) + "\n";
  out += "    ki: " + shortest(g.ki) + "\n";
  out += "    kd: " + shortest(g.kd) + "\n";
  out += "# knee_tune " + std::string(KNEECTL_VERSION) + ": " + config_path + ", " + kneectl::to_string(options.loop) +
         " loop with controller.scheduler.type=" + kneectl::to_string(scenario.loop.controller.scheduler.type) + ", cost " + cost_name +
         " over " + window_desc + "\n";
  out += "# start gains: " + gains_text(result.start) + "\n";
  out += "# cost before: " + cost_text(result.before, options.cost) + "\n";
  out += "# cost after: " + cost_text(result.after, options.cost) + "\n";
  out += "# RMS error before: " + shortest(b.rms_error_deg) + " deg, after: " + shortest(a.rms_error_deg) + " deg\n";
  out += "# max |error| after the ramp before: " + shortest(b.max_abs_error_after_ramp_deg) +
         " deg, after: " + shortest(a.max_abs_error_after_ramp_deg) + " deg\n";
  if (check_hybrid) {
    const std::string sched = kneectl::to_string(configured_scheduler);
    out += "# as configured (scheduler " + sched + ", not searched): cost before: " +
           cost_text(hybrid_before, options.cost) + ", after: " + cost_text(hybrid_after, options.cost) + "\n";
    out += "# as configured: max |error| at hand-overs before: " +
           shortest(hybrid_before.summary.max_abs_error_handover_deg) +
           " deg, after: " + shortest(hybrid_after.summary.max_abs_error_handover_deg) + " deg\n";
    if (!hybrid_after.ok) out += "# WARNING: the tuned gains fail the run as configured: " + hybrid_after.failure + "\n";
  }
  out += "# evaluations: " + std::to_string(result.evaluations) + " (" + result.stop_reason + ")\n";
  const bool written = std::fwrite(out.data(), 1, out.size(), stdout) == out.size();
  if (std::fflush(stdout) != 0 || !written) {
    error_line("cannot write to stdout");
    return kExitRun;
  }
  return kExitOk;
}
