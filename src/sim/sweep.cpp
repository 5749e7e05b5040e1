#include "sim/sweep.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <limits>
#include <mutex>
#include <numbers>
#include <set>
#include <thread>
#include <vector>

#include "sim/batch_runner.hpp"
#include "sim/csv_writer.hpp"
#include "sim/run_metrics.hpp"
#include "sim/run_scenario.hpp"
#include "config/scenario_config.hpp"
#include "sim/seeded_rng.hpp"
#include "config/text_format.hpp"

namespace kneectl {

namespace {

// A truncated draw is redrawn at most this often; load_sweep() refuses bounds
// that keep less than 1 % of the distribution (sweep_file.cpp), so the
// chance of running out is below 0.99^10000 ≈ 2e-44.
constexpr int kMaxRedraws = 10'000;

std::string csv_cell(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"') out += "\"\"";
    else if (c == '\n' || c == '\r') out += ' ';
    else out += c;
  }
  return out + "\"";
}

std::string metric(double v) { return std::isfinite(v) ? shortest_text(v) : std::string(); }

// After the summary figures with a sweep column (run_metrics.hpp), in their order.
constexpr const char* kExtraColumns = "mode_switches,first_switch_t_s,fault,fault_t_s";

std::string metric_columns() {
  std::string out = "status,reason";
  for (const SummaryFigure& f : sweep_figures()) out += "," + std::string(f.name);
  return out + "," + kExtraColumns;
}

std::string row_prefix(const ScenarioDraw& d) {
  std::string out = std::to_string(d.index) + "," + std::to_string(d.seed);
  for (const Override& o : d.values) out += "," + csv_cell(o.value);
  return out;
}

// A row for a scenario that did not run: its reason and empty metrics.
std::string failed_row(const ScenarioDraw& d, const char* status, const std::string& reason) {
  std::string out = row_prefix(d) + "," + status + "," + csv_cell(reason);
  for (const SummaryFigure& f : sweep_figures()) out += f.whole != nullptr ? ",0" : ",";
  return out + ",,,,\n";  // the extra columns
}

struct FaultWatch {
  int fault = 0;
  double fault_t_s = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace

// ---- the generator --------------------------------------------------------------------
namespace sweep_rng {

std::uint64_t splitmix64(std::uint64_t& state) noexcept { return rng::splitmix64(state); }

std::uint64_t scenario_seed(std::uint64_t seed, std::uint64_t index) noexcept {
  std::uint64_t s = seed;
  const std::uint64_t a = splitmix64(s);
  std::uint64_t t = a ^ index;
  return splitmix64(t);
}

double uniform_open(std::uint64_t& state) noexcept { return rng::uniform_open(state); }

double standard_normal(std::uint64_t& state) noexcept {
  // Box–Muller, one of the pair (a draw is a fixed number of generator steps).
  const double u1 = uniform_open(state);
  const double u2 = uniform_open(state);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace sweep_rng

ScenarioDraw draw_scenario(const SweepSpec& spec, std::uint64_t index) {
  ScenarioDraw d;
  d.index = index;
  // Grid point g (the last grid parameter varies fastest), sample j. The
  // random draws depend on (seed, j) only: sample j is the same patient at
  // every grid point (common random numbers), so grid points compare on the
  // same cohort.
  const std::uint64_t j = index % spec.samples;
  std::uint64_t g = index / spec.samples;
  d.seed = sweep_rng::scenario_seed(spec.seed, j);
  d.values.resize(spec.parameters.size());
  for (std::size_t i = spec.parameters.size(); i-- > 0;) {
    const SweepParameter& p = spec.parameters[i];
    d.values[i].key_path = p.key;
    if (p.distribution != Distribution::grid) continue;
    d.values[i].value = p.grid[g % p.grid.size()];
    g /= p.grid.size();
  }
  for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
    const SweepParameter& p = spec.parameters[i];
    if (p.distribution == Distribution::grid) continue;
    // Each parameter its own stream, so adding one leaves the others' draws alone.
    std::uint64_t state = d.seed ^ (0xD1B54A32D192ED03ULL * (i + 1));
    const double lo = p.min.value_or(-std::numeric_limits<double>::infinity());
    const double hi = p.max.value_or(std::numeric_limits<double>::infinity());
    double x = std::numeric_limits<double>::quiet_NaN();
    bool inside = false;
    for (int attempt = 0; attempt < kMaxRedraws && !inside; ++attempt) {
      switch (p.distribution) {
        case Distribution::normal: x = p.a + p.b * sweep_rng::standard_normal(state); break;
        case Distribution::lognormal: x = p.a * std::exp(p.b * sweep_rng::standard_normal(state)); break;
        case Distribution::uniform: x = p.a + (p.b - p.a) * sweep_rng::uniform_open(state); break;
        case Distribution::grid: break;
      }
      inside = x >= lo && x <= hi;
    }
    if (!inside && d.failure.empty())
      d.failure = p.key + ": no draw inside [min, max] in " + std::to_string(kMaxRedraws) + " tries";
    d.values[i].value = inside ? shortest_text(x) : std::string();
  }
  return d;
}

SweepBase load_sweep_base(const std::string& config_path, const std::vector<Override>& overrides,
                          const SweepSpec& spec) {
  SweepBase base;
  base.path = config_path;
  base.overrides = overrides;
  // Read as the loader reads it (its limit and messages).
  TextFile file = read_text_file(config_path, LoaderLimits{}.max_file_bytes, "YAML file", "config file");
  if (!file.problem.empty()) throw ConfigError(config_path, "", 0, file.problem);
  base.text = std::move(file.text);
  static_cast<void>(load_scenario_text(base.text, base.path, base.overrides));  // the base alone
  const std::span<const schema::Key> keys = schema::config_schema();
  for (const SweepParameter& p : spec.parameters) {
    const std::string where = spec.source + (p.line ? ":" + std::to_string(p.line) : std::string()) +
                              ": parameters." + p.key + ": ";
    const auto it = std::find_if(keys.begin(), keys.end(), [&p](const schema::Key& k) { return k.path == p.key; });
    if (p.distribution != Distribution::grid && it != keys.end() && it->type != schema::Type::number &&
        it->type != schema::Type::angle)
      throw SweepError(where + "a random draw needs a number key; use grid for this one");
    // Every key through the loader's own checks: unknown keys with their
    // suggestion, and each grid value as --set would take it.
    std::vector<std::string> values = p.grid;
    if (values.empty()) values.push_back(shortest_text(p.distribution == Distribution::uniform ? 0.5 * (p.a + p.b) : p.a));
    for (const std::string& v : values) {
      std::vector<Override> o = base.overrides;
      o.push_back({p.key, v});
      try {
        static_cast<void>(load_scenario_text(base.text, base.path, o));
      } catch (const ConfigError& e) {
        // Unknown keys and sections always stop the sweep; so does a grid
        // value the key itself refuses. A rule between keys that this value
        // breaks (with other draws it may not), or a random draw's centre
        // out of range, is left to the rows.
        const bool unknown = e.problem().rfind("unknown key", 0) == 0 ||
                             e.problem().find("is a section") != std::string::npos;
        if (unknown || (p.distribution == Distribution::grid && e.key_path() == p.key))
          throw SweepError(where + e.problem());
      }
    }
  }
  return base;
}

std::string sweep_csv_header(const SweepSpec& spec) {
  std::string out = "index,seed";
  for (const SweepParameter& p : spec.parameters) out += "," + p.key;
  return out + "," + metric_columns();
}

namespace {

// One scenario of a sweep in three parts, so that the batched simulator can
// interleave many: the constructor draws, loads and opens the run's CSV (or
// has the row of a scenario that cannot run: done()), record() takes each
// tick, finish() writes the row.
class SweepRun {
 public:
  SweepRun(const SweepBase& base, const SweepSpec& spec, std::uint64_t index, const std::string& runs_dir)
      : d_(draw_scenario(spec, index)), runs_dir_(runs_dir) {
    if (!d_.failure.empty()) {
      stop(failed_row(d_, "draw_failed", d_.failure));
      return;
    }
    try {
      std::vector<Override> overrides = base.overrides;
      overrides.insert(overrides.end(), d_.values.begin(), d_.values.end());
      scenario_.emplace(load_scenario_text(base.text, base.path, overrides));
      metrics_.emplace(MetricsOptions{scenario_->reference_settled_s(), 30.0});
      if (!runs_dir.empty()) {
        const std::string path = runs_dir + "/scenario_" + std::to_string(index) + ".csv";
        file_ = std::fopen(path.c_str(), "w");
        if (file_ == nullptr) {
          stop(failed_row(d_, "error", "cannot write " + path));
          return;
        }
        csv_.emplace(file_);
        csv_->write_header();
      }
      if (scenario_->integrator == Integrator::cvode && !cvode_built()) {
        close();
        stop(failed_row(d_, "error", "the cvode integrator is not built into this program"));
      }
    } catch (const ConfigError& e) {
      stop(failed_row(d_, "invalid", e.what()));
    } catch (const std::exception& e) {
      stop(failed_row(d_, "error", e.what()));
    }
  }
  SweepRun(const SweepRun&) = delete;
  SweepRun& operator=(const SweepRun&) = delete;
  ~SweepRun() { close(); }

  [[nodiscard]] bool done() const noexcept { return done_; }
  [[nodiscard]] const Scenario& scenario() const noexcept { return *scenario_; }
  ScenarioOutcome take() { return std::move(out_); }

  // Records arrive on a worker thread in the batched path, where an
  // exception would end the process: it is kept and becomes the scenario's
  // error row in finish(), as run_sweep_scenario makes one in the scalar path.
  void record(const TickRecord<double>& record) {
    if (!record_error_.empty()) return;
    try {
      const CsvRow row = make_csv_row(record);
      if (csv_) csv_->write_row(row);
      metrics_->add(row, record.tick, (record.command.status & status::mode_changed) != 0);
      if (watch_.fault == 0 && row.fault != 0) {
        watch_.fault = row.fault;
        watch_.fault_t_s = row.t_s;
      }
    } catch (const std::exception& e) {
      record_error_ = *e.what() != '\0' ? e.what() : "error";
    }
  }

  ScenarioOutcome finish(const RunOutcome& outcome) {
    try {
      const RunResult& result = outcome.result;
      const std::string& integrator_failure = outcome.integrator_failure;
      if (csv_) {
        const bool written = csv_->flush();
        csv_.reset();
        const bool closed = std::fclose(file_) == 0;
        file_ = nullptr;
        if (!closed || !written) return failed(failed_row(d_, "error", "cannot write the run's CSV to " + runs_dir_));
      }
      if (!record_error_.empty()) return failed(failed_row(d_, "error", record_error_));
      const RunSummary s = metrics_->summary();
      std::string status = "completed";
      std::string reason;
      const double rate = scenario_->rate_hz;
      if (result.status == RunStatus::non_finite_state) {
        status = "non_finite_state";
        reason = "the plant state is not finite at t = " + shortest_text(static_cast<double>(result.failed_tick) / rate) + " s";
      } else if (result.status == RunStatus::integrator_failed) {
        status = "integrator_failed";
        reason = "the integrator could not reach t = " + shortest_text(static_cast<double>(result.failed_tick) / rate) +
                 " s" + (integrator_failure.empty() ? "" : ": " + integrator_failure);
      } else if (watch_.fault != 0) {
        status = "fault";
        reason = "safety fault " + std::to_string(watch_.fault) + " latched at t = " + shortest_text(watch_.fault_t_s) +
                 " s (docs/safety.md)";
      }
      out_.ok = status == "completed";
      out_.row = row_prefix(d_) + "," + status + "," + csv_cell(reason);
      for (const SummaryFigure& f : sweep_figures()) out_.row += "," + figure_text(f, s, "");
      out_.row += "," + std::to_string(s.switches.size()) + "," +
                  (s.switches.empty() ? "" : shortest_text(s.switches[0].t_s)) + "," + std::to_string(watch_.fault) +
                  "," + metric(watch_.fault_t_s) + "\n";
    } catch (const std::exception& e) {
      out_.ok = false;
      out_.row = failed_row(d_, "error", e.what());
    }
    return take();
  }

 private:
  void stop(std::string row) {
    done_ = true;
    out_.ok = false;
    out_.row = std::move(row);
  }
  ScenarioOutcome failed(std::string row) {
    stop(std::move(row));
    return take();
  }
  void close() noexcept {
    csv_.reset();
    if (file_ != nullptr) std::fclose(file_);
    file_ = nullptr;
  }

  ScenarioDraw d_;
  std::string runs_dir_;
  std::optional<Scenario> scenario_;
  std::optional<RunMetrics> metrics_;
  FaultWatch watch_;
  std::string record_error_;  // what a record() threw, if it did
  std::FILE* file_ = nullptr;
  std::optional<CsvWriter> csv_;
  ScenarioOutcome out_;
  bool done_ = false;
};

// A sweep scenario in a lane of the batched simulator.
class SweepJob final : public BatchJob {
 public:
  using Deposit = std::function<void(std::uint64_t, ScenarioOutcome)>;
  SweepJob(std::uint64_t k, std::unique_ptr<SweepRun> run, const Deposit& deposit)
      : k_(k), run_(std::move(run)), deposit_(deposit) {}
  const Scenario& scenario() const noexcept override { return run_->scenario(); }
  void record(const TickRecord<double>& record) override { run_->record(record); }
  void finish(const RunOutcome& outcome, double /*torque_evaluations*/) override {
    deposit_(k_, run_->finish(outcome));
  }

 private:
  std::uint64_t k_;
  std::unique_ptr<SweepRun> run_;
  const Deposit& deposit_;
};

}  // namespace

ScenarioOutcome run_sweep_scenario(const SweepBase& base, const SweepSpec& spec, std::uint64_t index,
                                   const std::string& runs_dir) {
  SweepRun run(base, spec, index, runs_dir);
  if (run.done()) return run.take();
  try {
    const RunOutcome outcome = run_scenario(run.scenario(), [&run](const TickRecord<double>& r) { run.record(r); });
    return run.finish(outcome);
  } catch (const ConfigError& e) {
    return ScenarioOutcome{failed_row(draw_scenario(spec, index), "invalid", e.what()), false};
  } catch (const std::exception& e) {
    return ScenarioOutcome{failed_row(draw_scenario(spec, index), "error", e.what()), false};
  }
}

std::vector<Override> with_sweep_integrator(const std::string& integrator, const std::vector<Override>& overrides) {
  std::vector<Override> out;
  if (integrator != "base") out.push_back({"simulation.integrator", integrator});
  out.insert(out.end(), overrides.begin(), overrides.end());
  return out;
}

std::uint64_t shard_size(const SweepSpec& spec, const SweepOptions& options) noexcept {
  const std::uint64_t n = spec.scenario_count();
  if (options.shard_index >= n) return 0;
  return (n - options.shard_index + options.shard_count - 1) / options.shard_count;
}

std::uint64_t run_sweep(const SweepBase& base, const SweepSpec& spec, const SweepOptions& options,
                        const std::function<void(const std::string&)>& emit,
                        const std::function<void(std::uint64_t, std::uint64_t)>& progress, double progress_period_s) {
  const std::uint64_t total = shard_size(spec, options);
  const unsigned jobs = static_cast<unsigned>(std::clamp<std::uint64_t>(options.jobs, 1, std::max<std::uint64_t>(total, 1)));
  std::vector<std::optional<ScenarioOutcome>> done(total);
  std::atomic<std::uint64_t> next{0};
  std::mutex m;
  std::condition_variable cv;
  std::uint64_t finished = 0;
  const SweepJob::Deposit deposit = [&](std::uint64_t k, ScenarioOutcome o) {
    {
      const std::lock_guard<std::mutex> lock(m);
      done[k] = std::move(o);
      ++finished;
    }
    cv.notify_one();
  };
  const auto index_of = [&options](std::uint64_t k) { return options.shard_index + k * options.shard_count; };
  // One scenario at a time (options.batched off, or a scenario on another
  // integrator than rk4-adaptive).
  const auto work = [&] {
    for (std::uint64_t k = next++; k < total; k = next++)
      deposit(k, run_sweep_scenario(base, spec, index_of(k), options.runs_dir));
  };
  // The batched simulator on this thread: its lanes take the next scenarios
  // as they free up; the rest run one at a time in between.
  const auto work_batched = [&] {
    run_batched([&]() -> std::unique_ptr<BatchJob> {
      for (std::uint64_t k = next++; k < total; k = next++) {
        auto run = std::make_unique<SweepRun>(base, spec, index_of(k), options.runs_dir);
        if (run->done()) {
          deposit(k, run->take());
        } else if (run->scenario().integrator != Integrator::rk4_adaptive) {
          run.reset();
          deposit(k, run_sweep_scenario(base, spec, index_of(k), options.runs_dir));
        } else {
          return std::make_unique<SweepJob>(k, std::move(run), deposit);
        }
      }
      return nullptr;
    }, options.lanes);
  };
  // The workers run the scenarios; the caller's thread only writes rows in
  // order and reports progress (so it does both while the sweep runs, also
  // with one job).
  std::vector<std::thread> threads;
  for (unsigned i = 0; i < jobs; ++i) {
    if (options.batched)
      threads.emplace_back(work_batched);
    else
      threads.emplace_back(work);
  }
  std::uint64_t failed = 0;
  std::uint64_t emitted = 0;
  auto last_progress = std::chrono::steady_clock::now();
  const auto period = std::chrono::duration<double>(progress_period_s);
  while (emitted < total) {
    std::vector<ScenarioOutcome> ready;
    std::uint64_t finished_now = 0;
    {
      std::unique_lock<std::mutex> lock(m);
      cv.wait_for(lock, std::chrono::duration_cast<std::chrono::steady_clock::duration>(period),
                  [&] { return done[emitted].has_value(); });
      while (emitted < total && done[emitted]) {
        ready.push_back(std::move(*done[emitted]));
        done[emitted].reset();
        ++emitted;
      }
      finished_now = finished;
    }
    for (const ScenarioOutcome& o : ready) {
      if (!o.ok) ++failed;
      emit(o.row);
    }
    const auto now = std::chrono::steady_clock::now();
    if (progress && now - last_progress >= period && emitted < total) {
      progress(finished_now, total);
      last_progress = now;
    }
  }
  for (std::thread& t : threads) t.join();
  if (progress) progress(total, total);
  return failed;
}

}  // namespace kneectl
