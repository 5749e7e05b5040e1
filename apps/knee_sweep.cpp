// knee_sweep: runs every scenario of a sweep file (grids and seeded random
// draws over config keys, docs/sweep.md) in process and writes one summary
// row per scenario as CSV, to stdout or --out.
//
// Exit codes (as knee_sim): 0 the sweep ran (failed scenarios are rows, and
// counted on stderr); 2 usage (bad options, bad --shard, bad --set syntax);
// 3 configuration (the base config or the sweep file rejected: one line
// naming the file, line and key); 4 the output could not be written.
// Everything that can fail with 2 or 3 is checked before the first row, and
// --out is written to a temporary file renamed at the end, so a bad input or
// an interrupted sweep leaves no partial results file.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cli_support.hpp"
#include "config/config_loader.hpp"
#include "sim/sweep.hpp"

namespace {

using namespace kneectl::cli;
constexpr const char* kProgram = "knee_sweep";

void error_line(const std::string& message) { kneectl::cli::error_line(kProgram, message); }

// "i/N" with 0 <= i < N (Slurm's SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT for --array=0-(N-1)).
std::optional<std::pair<std::uint64_t, std::uint64_t>> parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) return std::nullopt;
  std::uint64_t i = 0, n = 0;
  const char* b = text.data();
  const auto r1 = std::from_chars(b, b + slash, i);
  const auto r2 = std::from_chars(b + slash + 1, b + text.size(), n);
  if (r1.ec != std::errc{} || r1.ptr != b + slash || r2.ec != std::errc{} || r2.ptr != b + text.size() || slash == 0 ||
      n == 0 || i >= n)
    return std::nullopt;
  return std::pair{i, n};
}

std::string clock_text(double seconds) {
  if (!(seconds >= 0) || seconds > 1e7) return "?";
  const auto s = static_cast<long long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  else std::snprintf(buf, sizeof buf, "%lld:%02lld", s / 60, s % 60);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"knee_sweep: run a sweep (grids and seeded draws over config keys) in process; one CSV row per scenario"};
  std::string config_path, sweep_path, out_path, shard_text, runs_dir;
  std::vector<std::string> sets;
  std::string integrator = kneectl::kSweepDefaultIntegrator;
  unsigned jobs = 1;
  bool scalar = false;
  app.add_option("--config", config_path, "base scenario YAML (e.g. config/paper.yaml)")->required();
  app.add_option("--sweep", sweep_path, "sweep YAML: seed, samples, parameters (docs/sweep.md)")->required();
  app.add_option("--jobs", jobs, "worker threads (0: one per hardware thread)");
  app.add_option("--shard", shard_text, "i/N: run only the scenarios with index % N == i (0 <= i < N)");
  app.add_option("--out", out_path, "write the CSV here instead of stdout");
  app.add_option("--set", sets, "override one base config value before the draws (repeatable)")->allow_extra_args(false);
  app.add_option("--runs-dir", runs_dir, "also write each scenario's per-tick CSV as DIR/scenario_<index>.csv");
  app.add_option("--integrator", integrator,
                 "simulation.integrator for every scenario (default rk4-adaptive; base: the base file's)");
  app.add_flag("--scalar", scalar, "one scenario at a time instead of the batched simulator (the same rows)");
  if (const std::optional<int> stop = parse(app, kProgram, argc, argv)) return *stop;
  kneectl::SweepOptions options;
  options.batched = !scalar;
  options.jobs = jobs == 0 ? std::max(1u, std::thread::hardware_concurrency()) : jobs;
  options.runs_dir = runs_dir;
  if (!shard_text.empty()) {
    const auto shard = parse_shard(shard_text);
    if (!shard) {
      error_line("--shard \"" + shard_text + "\": expected i/N with 0 <= i < N, e.g. 0/4");
      return kExitUsage;
    }
    options.shard_index = shard->first;
    options.shard_count = shard->second;
  }
  const std::optional<std::vector<kneectl::Override>> parsed_sets = parse_sets(kProgram, sets);
  if (!parsed_sets) return kExitUsage;
  const std::vector<kneectl::Override> overrides = kneectl::with_sweep_integrator(integrator, *parsed_sets);
  if (!runs_dir.empty() && !std::filesystem::is_directory(runs_dir)) {
    error_line("--runs-dir " + runs_dir + ": not a directory");
    return kExitUsage;
  }

  kneectl::SweepSpec spec;
  kneectl::SweepBase base;
  if (const std::optional<int> stop = load_or_exit<kneectl::SweepError>(kProgram, config_path, [&] {
        spec = kneectl::load_sweep(sweep_path);
        base = kneectl::load_sweep_base(config_path, overrides, spec);
      }))
    return *stop;

  std::string tmp_path;
  std::FILE* out = stdout;
  if (!out_path.empty()) {
    tmp_path = out_path + ".partial." + std::to_string(::getpid());
    out = std::fopen(tmp_path.c_str(), "w");
    if (out == nullptr) {
      error_line("--out " + out_path + ": cannot write: " + std::strerror(errno));
      return kExitUsage;
    }
  }

  const std::uint64_t total = kneectl::shard_size(spec, options);
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  const auto start = std::chrono::steady_clock::now();
  std::fprintf(stderr, "knee_sweep: %llu scenarios (%llu grid points x %llu samples)%s, %u jobs\n",
               static_cast<unsigned long long>(spec.scenario_count()),
               static_cast<unsigned long long>(spec.grid_points), static_cast<unsigned long long>(spec.samples),
               options.shard_count > 1 ? (", shard " + shard_text + ": " + std::to_string(total)).c_str() : "",
               options.jobs);
  const auto progress = [&](std::uint64_t done, std::uint64_t n) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double eta = done > 0 ? elapsed * static_cast<double>(n - done) / static_cast<double>(done) : -1.0;
    const double pct = n > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(n) : 100.0;
    if (tty) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(pct / 100.0 * kWidth);
      std::string bar(static_cast<std::size_t>(filled), '#');
      bar.resize(kWidth, '-');
      std::fprintf(stderr, "\r[%s] %llu/%llu %5.1f%% elapsed %s ETA %s ", bar.c_str(),
                   static_cast<unsigned long long>(done), static_cast<unsigned long long>(n), pct,
                   clock_text(elapsed).c_str(), done == n ? "0:00" : clock_text(eta).c_str());
      if (done == n) std::fputc('\n', stderr);
    } else {
      std::fprintf(stderr, "knee_sweep: %llu/%llu scenarios (%.1f%%), %s elapsed, ETA %s\n",
                   static_cast<unsigned long long>(done), static_cast<unsigned long long>(n), pct,
                   clock_text(elapsed).c_str(), done == n ? "0:00" : clock_text(eta).c_str());
    }
    std::fflush(stderr);
  };

  bool write_ok = true;
  const std::string header = kneectl::sweep_csv_header(spec) + "\n";
  write_ok = std::fputs(header.c_str(), out) >= 0;
  const auto emit = [&](const std::string& row) {
    if (write_ok) write_ok = std::fwrite(row.data(), 1, row.size(), out) == row.size();
  };
  const std::uint64_t failed = kneectl::run_sweep(base, spec, options, emit, progress, tty ? 0.2 : 5.0);
  if (std::fflush(out) != 0) write_ok = false;
  if (out != stdout) {
    if (std::fclose(out) != 0) write_ok = false;
    if (write_ok && std::rename(tmp_path.c_str(), out_path.c_str()) != 0) write_ok = false;
    if (!write_ok) std::remove(tmp_path.c_str());
  }
  if (!write_ok) {
    error_line("cannot write the results" + (out_path.empty() ? std::string(" to stdout") : " to " + out_path) + ": " +
               std::strerror(errno));
    return kExitRun;
  }
  std::fprintf(stderr, "knee_sweep: %llu scenarios, %llu failed (rows with status other than completed)\n",
               static_cast<unsigned long long>(total), static_cast<unsigned long long>(failed));
  return kExitOk;
}
