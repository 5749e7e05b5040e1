// Cohort sweeps (docs/sweep.md): a sweep file names config keys and how each
// varies (a grid of values or a seeded random draw), knee_sweep runs every
// scenario in process and writes one summary row per scenario. A scenario's
// draws depend only on (seed, index), through the one seeded generator
// (seeded_rng.hpp: splitmix64, with Box–Muller here), so rows do not depend
// on --jobs, --shard or the standard library's distributions. Not real-time
// code: it parses files, allocates and runs threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/config_loader.hpp"

namespace kneectl {

// A bad sweep file: what() is one line, `sweep.yaml:5: parameters.<key>.sd: ...`.
class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What keeps any sweep file bounded in time and memory.
struct SweepLimits {
  std::size_t max_file_bytes = std::size_t{1} << 16;  // 64 KiB
  std::size_t max_parameters = 64;
  std::size_t max_grid_values = 10'000;        // per grid parameter
  std::uint64_t max_scenarios = 1'000'000;     // grid points × samples
};

enum class Distribution : std::uint8_t { grid, normal, uniform, lognormal };

struct SweepParameter {
  std::string key;  // a config key path, e.g. plant.muscle.c0
  Distribution distribution = Distribution::grid;
  std::vector<std::string> grid;  // grid: the values as written (any scalar the key takes)
  // normal: mean, sd; uniform: min, max; lognormal: median, sigma.
  double a = 0.0;
  double b = 0.0;
  // Truncation of a random draw (resampled until inside); absent = none.
  std::optional<double> min;
  std::optional<double> max;
  std::size_t line = 0;  // in the sweep file
};

struct SweepSpec {
  std::string source;  // the sweep file, for messages
  std::uint64_t seed = 0;
  std::uint64_t samples = 1;  // random draws per grid point
  std::vector<SweepParameter> parameters;  // in the file's order (the columns)
  std::uint64_t grid_points = 1;           // product of the grid sizes
  [[nodiscard]] std::uint64_t scenario_count() const noexcept { return grid_points * samples; }
};

// Reads and checks a sweep file's shape (keys, distributions, numbers,
// bounds). Throws SweepError.
[[nodiscard]] SweepSpec load_sweep(const std::string& path, const SweepLimits& limits = {});
[[nodiscard]] SweepSpec load_sweep_text(const std::string& text, const std::string& source_name,
                                        const SweepLimits& limits = {});

// One scenario's values, as override text in the key's own unit.
struct ScenarioDraw {
  std::uint64_t index = 0;
  std::uint64_t seed = 0;  // the scenario's own 64-bit seed, from (seed, index)
  std::vector<Override> values;  // one per parameter, in the file's order
  std::string failure;  // non-empty when a draw could not be made (truncation never hit)
};
[[nodiscard]] ScenarioDraw draw_scenario(const SweepSpec& spec, std::uint64_t index);

// The base configuration of a sweep: the file's text, loaded once per scenario
// with the scenario's overrides on top (the same checks as --set).
struct SweepBase {
  std::string path;
  std::string text;
  std::vector<Override> overrides;  // --set on the command line, before the draws
};
// Reads the base and checks that the sweep fits it: every key is a config key,
// random draws only on number keys, the base loads. Throws SweepError (the
// sweep file's key named) or ConfigError (the base's problem).
[[nodiscard]] SweepBase load_sweep_base(const std::string& config_path, const std::vector<Override>& overrides,
                                        const SweepSpec& spec);

// The summary CSV: header (no newline) and one row (with its newline).
[[nodiscard]] std::string sweep_csv_header(const SweepSpec& spec);

struct ScenarioOutcome {
  std::string row;        // the CSV line
  bool ok = true;         // status "completed"
};
// Runs scenario `index`; a failure is a row with its reason, never an
// exception. `runs_dir` non-empty: also writes runs_dir/scenario_<index>.csv.
[[nodiscard]] ScenarioOutcome run_sweep_scenario(const SweepBase& base, const SweepSpec& spec, std::uint64_t index,
                                                 const std::string& runs_dir = {});

struct SweepOptions {
  unsigned jobs = 1;
  std::uint64_t shard_index = 0;  // this shard takes the indices ≡ shard_index (mod shard_count)
  std::uint64_t shard_count = 1;
  std::string runs_dir;
  // The batched simulator (batch_runner.hpp) for rk4-adaptive scenarios, each
  // job thread with its own lanes; off: one scenario at a time (the same rows).
  bool batched = true;
  std::size_t lanes = 0;  // per job thread; 0: the SIMD kernel's width
};

// The integrator a sweep runs unless told otherwise (knee_sweep --integrator,
// kneectl.sweep(integrator=)): error-controlled RK4, within 1e-6 rad of CVODE
// on θ (docs/performance.md). "base" keeps the base file's simulation.integrator.
inline constexpr const char* kSweepDefaultIntegrator = "rk4-adaptive";
// `overrides` with simulation.integrator = `integrator` in front (nothing for
// "base"), so that a --set simulation.integrator still has the last word.
[[nodiscard]] std::vector<Override> with_sweep_integrator(const std::string& integrator,
                                                          const std::vector<Override>& overrides);

// The indices of one shard, in order.
[[nodiscard]] std::uint64_t shard_size(const SweepSpec& spec, const SweepOptions& options) noexcept;

// Runs the shard on `jobs` threads. `emit` receives the rows in index order
// (on the calling thread); `progress(done, total)` is called on the calling
// thread about every `progress_period_s`, and once at the end. Returns the
// number of failed scenarios.
std::uint64_t run_sweep(const SweepBase& base, const SweepSpec& spec, const SweepOptions& options,
                        const std::function<void(const std::string&)>& emit,
                        const std::function<void(std::uint64_t, std::uint64_t)>& progress = {},
                        double progress_period_s = 0.5);

// The generator (exposed for tests): splitmix64 steps and the draws built on it.
namespace sweep_rng {
[[nodiscard]] std::uint64_t splitmix64(std::uint64_t& state) noexcept;
[[nodiscard]] std::uint64_t scenario_seed(std::uint64_t seed, std::uint64_t index) noexcept;
[[nodiscard]] double uniform_open(std::uint64_t& state) noexcept;  // in (0, 1)
[[nodiscard]] double standard_normal(std::uint64_t& state) noexcept;
}  // namespace sweep_rng

}  // namespace kneectl
