#include "sim/fit.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <string_view>

#include "config/config_loader.hpp"
#include "kneectl/open_loop.hpp"
#include "kneectl/plant.hpp"
#include "kneectl/rk4.hpp"
#include "config/scenario_config.hpp"
#include "config/text_format.hpp"

namespace kneectl {

namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// A trial is read whole: a 1 h session at 100 Hz from knee_sim is ~75 MB.
constexpr std::uintmax_t kMaxTrialBytes = std::uintmax_t{256} << 20;
// Jet width: up to this many keys in one forward pass (the 11 fit in one).
constexpr int kJetStride = 12;
constexpr std::size_t kMaxKeys = 24;
// Each fitted key is start · e^q; q is bounded so a bad step cannot leave the
// model's physical range: at most 3 times or a third of BASE's value.
constexpr double kMaxLogStep = 1.0986122886681098;  // ln 3
// The search may integrate with fewer RK4 substeps than BASE's when, at the
// start, the replay's θ stays this close to BASE's on every row: 1/300 of a
// 0.3° sensor's noise. The optimum and its covariance are BASE's integration.
constexpr double kSearchErrorDeg = 1e-3;
// Ceres sees z = q + 1, not q: its parameter tolerance is relative to |z|,
// and with q (0 at the start) a fit that starts at its optimum, as from the
// patient's own values, would iterate until a step of 1e-16. With z a step
// below 1e-8 of the value stops it.
constexpr double kOffset = 1.0;
// The whiteness check's block: residual means over 0.1 s (docs/identification.md).
constexpr double kBlockS = 0.1;

// The patient the replay runs: the plant, its eq 4 and the fit-only strength.
template <typename T>
struct Patient {
  PlantParams<T> plant{};
  StimulatorParams<T> stimulator{};
  T strength = T(1);
};

enum class Field : std::uint8_t {
  mass_kg, com_distance_m, inertia_kgm2,
  phi0_rad, d1, d2, d3, d4, d5, d6,
  c0, c1, c2, c3, strength, activation_tau_s, fatigue_tau_s, recovery_tau_s,
  threshold_current_mA, saturation_current_mA,
};

struct KeyInfo {
  const char* key;
  Field field;
};

constexpr KeyInfo kKeys[] = {
    {"plant.shank.mass_kg", Field::mass_kg},
    {"plant.shank.com_distance_m", Field::com_distance_m},
    {"plant.shank.inertia_kgm2", Field::inertia_kgm2},
    {"plant.passive.phi0_rad", Field::phi0_rad},
    {"plant.passive.d1", Field::d1},
    {"plant.passive.d2", Field::d2},
    {"plant.passive.d3", Field::d3},
    {"plant.passive.d4", Field::d4},
    {"plant.passive.d5", Field::d5},
    {"plant.passive.d6", Field::d6},
    {"plant.muscle.c0", Field::c0},
    {"plant.muscle.c1", Field::c1},
    {"plant.muscle.c2", Field::c2},
    {"plant.muscle.c3", Field::c3},
    {"plant.muscle.strength", Field::strength},
    {"plant.muscle.activation_tau_s", Field::activation_tau_s},
    {"plant.muscle.fatigue_tau_s", Field::fatigue_tau_s},
    {"plant.muscle.recovery_tau_s", Field::recovery_tau_s},
    {"plant.stimulator.threshold_current_mA", Field::threshold_current_mA},
    {"plant.stimulator.saturation_current_mA", Field::saturation_current_mA},
};

template <typename T>
T& field_of(Patient<T>& p, Field f) {
  switch (f) {
    case Field::mass_kg: return p.plant.shank.mass_kg;
    case Field::com_distance_m: return p.plant.shank.com_distance_m;
    case Field::inertia_kgm2: return p.plant.shank.inertia_kgm2;
    case Field::phi0_rad: return p.plant.passive.phi0_rad;
    case Field::d1: return p.plant.passive.d1;
    case Field::d2: return p.plant.passive.d2;
    case Field::d3: return p.plant.passive.d3;
    case Field::d4: return p.plant.passive.d4;
    case Field::d5: return p.plant.passive.d5;
    case Field::d6: return p.plant.passive.d6;
    case Field::c0: return p.plant.muscle.c0;
    case Field::c1: return p.plant.muscle.c1;
    case Field::c2: return p.plant.muscle.c2;
    case Field::c3: return p.plant.muscle.c3;
    case Field::strength: return p.strength;
    case Field::activation_tau_s: return p.plant.muscle.dynamics.activation_tau_s;
    case Field::fatigue_tau_s: return p.plant.muscle.dynamics.fatigue_tau_s;
    case Field::recovery_tau_s: return p.plant.muscle.dynamics.recovery_tau_s;
    case Field::threshold_current_mA: return p.stimulator.threshold_current_mA;
    case Field::saturation_current_mA: return p.stimulator.saturation_current_mA;
  }
  return p.strength;  // unreachable: every Field is listed
}

template <typename T>
Patient<T> cast_patient(const Patient<double>& b) {
  Patient<T> p;
  p.plant.shank = {T(b.plant.shank.mass_kg), T(b.plant.shank.com_distance_m), T(b.plant.shank.inertia_kgm2),
                   T(b.plant.shank.gravity_mps2), T(b.plant.shank.theta_eq_rad)};
  const PassiveParams<double>& d = b.plant.passive;
  p.plant.passive = {T(d.phi0_rad), T(d.d1), T(d.d2), T(d.d3), T(d.d4), T(d.d5), T(d.d6)};
  const MuscleParams<double>& c = b.plant.muscle;
  p.plant.muscle.c0 = T(c.c0);
  p.plant.muscle.c1 = T(c.c1);
  p.plant.muscle.c2 = T(c.c2);
  p.plant.muscle.c3 = T(c.c3);
  p.plant.muscle.dynamics = {T(c.dynamics.activation_tau_s), T(c.dynamics.fatigue_tau_s),
                             T(c.dynamics.recovery_tau_s), T(c.dynamics.mu_min)};
  p.stimulator = {T(b.stimulator.threshold_current_mA), T(b.stimulator.saturation_current_mA)};
  p.strength = T(b.strength);
  return p;
}

// BASE with each fitted key at start · e^q (strength folded into c0–c2).
template <typename T>
Patient<T> patient_at(const Patient<double>& base, const std::vector<Field>& fields, const T* q) {
  using std::exp;
  Patient<T> p = cast_patient<T>(base);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    T& f = field_of(p, fields[i]);
    f = f * exp(q[i]);
  }
  p.plant.muscle.c0 = p.plant.muscle.c0 * p.strength;
  p.plant.muscle.c1 = p.plant.muscle.c1 * p.strength;
  p.plant.muscle.c2 = p.plant.muscle.c2 * p.strength;
  return p;
}

struct Trial {
  std::string file;
  std::vector<double> theta_deg, current_mA, torque_Nm;
  double omega0_rad_s = 0;
};

// The replay: the recorded current (through the patient's eq 4) and torque
// held over each tick, RK4 as knee_sim integrates; residuals θ_model − θ
// recorded in degrees at rows 1 … n−1 (row 0 is the initial state).
template <typename T>
bool replay(const Trial& tr, const Patient<double>& base, const std::vector<Field>& fields, const T* q, double dt_s,
            std::uint32_t substeps, T* residuals) {
  using std::isfinite;
  const Patient<T> p = patient_at(base, fields, q);
  const KneePlant<T> plant(p.plant);
  PlantState<T> x = make_plant_state(T(tr.theta_deg[0] * kRadPerDeg), T(tr.omega0_rad_s), T(0), T(1));
  const T span(dt_s);
  const T rad_per_deg(kRadPerDeg);
  for (std::size_t k = 0; k + 1 < tr.theta_deg.size(); ++k) {
    const PlantInput<T> in{T(tr.torque_Nm[k]), u_of_current(p.stimulator, T(tr.current_mA[k]))};
    x = rk4_integrate(x, span, substeps, [&plant, &in](const PlantState<T>& s) { return plant.derivative(s, in); });
    if (!isfinite(x[state_index::theta])) return false;
    residuals[k] = x[state_index::theta] / rad_per_deg - T(tr.theta_deg[k + 1]);
  }
  return true;
}

struct TrialResidual {
  const Trial* trial;
  const Patient<double>* base;
  const std::vector<Field>* fields;
  double dt_s;
  std::uint32_t substeps;

  template <typename T>
  bool operator()(T const* const* params, T* residuals) const {
    std::array<T, kMaxKeys> q;
    for (std::size_t i = 0; i < fields->size(); ++i) q[i] = params[0][i] - T(kOffset);
    return replay(*trial, *base, *fields, q.data(), dt_s, substeps, residuals);
  }
};

// ---- trial files --------------------------------------------------------------

std::string printable(std::string_view s, std::size_t max_chars = 40) {
  std::string out;
  for (const char c : s.substr(0, max_chars)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (s.size() > max_chars) out += "...";
  return "\"" + out + "\"";
}

[[noreturn]] void bad(const std::string& file, std::size_t line, const std::string& problem) {
  throw FitInputError(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + problem);
}

std::vector<std::string_view> split(std::string_view row) {
  std::vector<std::string_view> out;
  for (;;) {
    const std::size_t comma = row.find(',');
    out.push_back(row.substr(0, comma));
    if (comma == std::string_view::npos) return out;
    row.remove_prefix(comma + 1);
  }
}

// A knee_sim, knee_rt or Python CSV (or a lab system's with the same column
// names): t_s, theta_deg, current_mA, tau_motor_Nm, optionally omega_deg_s,
// one row per controller tick.
Trial read_trial(const std::string& file, double rate_hz) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) bad(file, 0, "cannot read the trial: " + ec.message());
  if (size > kMaxTrialBytes) bad(file, 0, "larger than 256 MiB; expected one trial's CSV");
  std::ifstream in(file, std::ios::binary);
  std::string text(static_cast<std::size_t>(size), '\0');
  if (!in.read(text.data(), static_cast<std::streamsize>(size))) bad(file, 0, "cannot read the trial");

  Trial tr;
  tr.file = file;
  constexpr const char* kNeeded[] = {"t_s", "theta_deg", "current_mA", "tau_motor_Nm"};
  std::array<std::size_t, 4> col{};
  std::size_t omega_col = std::numeric_limits<std::size_t>::max();
  std::size_t columns = 0;
  bool header = false;
  double t_first = 0, t_last = 0;
  const double dt_s = 1.0 / rate_hz;
  LineCursor lines(text);
  for (std::string_view row; lines.next(row);) {
    const std::size_t line = lines.line();
    if (row.empty()) continue;
    const std::vector<std::string_view> cells = split(row);
    if (!header) {
      for (std::size_t n = 0; n < 4; ++n) {
        const auto it = std::find(cells.begin(), cells.end(), kNeeded[n]);
        if (it == cells.end())
          bad(file, line, std::string("expected a header with t_s, theta_deg, current_mA and tau_motor_Nm; no ") +
                              kNeeded[n] + " in " + printable(row));
        col[n] = static_cast<std::size_t>(it - cells.begin());
      }
      const auto omega = std::find(cells.begin(), cells.end(), "omega_deg_s");
      if (omega != cells.end()) omega_col = static_cast<std::size_t>(omega - cells.begin());
      columns = cells.size();
      header = true;
      continue;
    }
    if (cells.size() != columns)
      bad(file, line, "expected " + std::to_string(columns) + " columns as in the header, got " +
                          std::to_string(cells.size()));
    double v[4] = {};
    for (std::size_t n = 0; n < 4; ++n) {
      const std::string_view x = cells[col[n]];
      const auto r = std::from_chars(x.data(), x.data() + x.size(), v[n]);
      if (x.empty() || r.ec != std::errc{} || r.ptr != x.data() + x.size() || !std::isfinite(v[n]))
        bad(file, line, std::string(kNeeded[n]) + ": expected a finite number, got " + printable(x));
    }
    if (!(v[2] >= 0)) bad(file, line, "current_mA: expected a current >= 0, got " + printable(cells[col[2]]));
    const std::size_t k = tr.theta_deg.size();
    if (k == 0) {
      t_first = v[0];
      if (omega_col != std::numeric_limits<std::size_t>::max()) {
        const std::string_view x = cells[omega_col];
        double w = 0;
        const auto r = std::from_chars(x.data(), x.data() + x.size(), w);
        if (x.empty() || r.ec != std::errc{} || r.ptr != x.data() + x.size() || !std::isfinite(w))
          bad(file, line, "omega_deg_s: expected a finite number, got " + printable(x));
        tr.omega0_rad_s = w * kRadPerDeg;
      }
    } else {
      if (!(v[0] > t_last)) bad(file, line, "t_s: time not increasing (" + printable(cells[col[0]]) + " after the previous row)");
      const double expected = t_first + static_cast<double>(k) * dt_s;
      if (std::abs(v[0] - expected) > 1e-6 * std::max(1.0, std::abs(expected)))
        bad(file, line, "t_s: expected one row per tick of BASE's simulation.rate_hz (" + std::to_string(rate_hz) +
                            " Hz, t = " + std::to_string(expected) + " s), got " + printable(cells[col[0]]));
    }
    t_last = v[0];
    tr.theta_deg.push_back(v[1]);
    tr.current_mA.push_back(v[2]);
    tr.torque_Nm.push_back(v[3]);
  }
  if (!header) bad(file, 0, "empty; expected a CSV header with t_s, theta_deg, current_mA and tau_motor_Nm");
  if (tr.theta_deg.size() < 2) bad(file, 0, "fewer than 2 rows; expected a recorded trial");
  return tr;
}

// ---- the fit ------------------------------------------------------------------

struct Residuals {
  double sum_sq = 0, lag_sum = 0;
  std::size_t n = 0;
  // The same of the means over blocks of `block` rows.
  double block_sum_sq = 0, block_lag_sum = 0;
  std::size_t blocks = 0;
};

Residuals residuals_at(const Trial& tr, const Patient<double>& base, const std::vector<Field>& fields,
                       const std::vector<double>& q, double dt_s, std::uint32_t substeps, std::size_t block,
                       bool& finite) {
  std::vector<double> r(tr.theta_deg.size() - 1);
  finite = replay(tr, base, fields, q.data(), dt_s, substeps, r.data());
  Residuals out;
  if (!finite) return out;
  for (std::size_t k = 0; k < r.size(); ++k) {
    out.sum_sq += r[k] * r[k];
    if (k > 0) out.lag_sum += r[k] * r[k - 1];
  }
  out.n = r.size();
  double previous = 0;
  for (std::size_t b = 0; (b + 1) * block <= r.size(); ++b) {
    double mean = 0;
    for (std::size_t k = b * block; k < (b + 1) * block; ++k) mean += r[k];
    mean /= static_cast<double>(block);
    out.block_sum_sq += mean * mean;
    if (b > 0) out.block_lag_sum += mean * previous;
    previous = mean;
    ++out.blocks;
  }
  return out;
}

// The fewest RK4 substeps (up to BASE's) whose replay at the start stays
// within kSearchErrorDeg of BASE's on every row of every trial; the gap found.
std::pair<std::uint32_t, double> search_substeps(const std::vector<Trial>& trials, const Patient<double>& base,
                                                 const std::vector<Field>& fields, double dt_s,
                                                 std::uint32_t substeps) {
  const std::vector<double> q0(fields.size(), 0.0);
  std::vector<std::vector<double>> reference;
  for (const Trial& tr : trials) {
    std::vector<double> r(tr.theta_deg.size() - 1);
    if (!replay(tr, base, fields, q0.data(), dt_s, substeps, r.data())) return {substeps, 0.0};
    reference.push_back(std::move(r));
  }
  for (std::uint32_t s = 1; s < substeps; ++s) {
    double gap = 0;
    bool finite = true;
    for (std::size_t t = 0; t < trials.size() && finite; ++t) {
      std::vector<double> r(reference[t].size());
      finite = replay(trials[t], base, fields, q0.data(), dt_s, s, r.data());
      for (std::size_t k = 0; k < r.size() && finite; ++k) gap = std::max(gap, std::abs(r[k] - reference[t][k]));
    }
    if (finite && gap <= kSearchErrorDeg) return {s, gap};
  }
  return {substeps, 0.0};
}

using fit_text::fixed;
using fit_text::fmt;

}  // namespace

const std::vector<std::string>& fittable_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    for (const KeyInfo& k : kKeys) out.emplace_back(k.key);
    return out;
  }();
  return keys;
}

FitReport fit(const FitRequest& request) {
  const auto started = std::chrono::steady_clock::now();
  FitReport report;
  report.config_path = request.config_path;
  const Scenario scenario = load_scenario(request.config_path, {});
  if (request.trials.empty()) throw FitInputError("--trial: expected at least one trial");
  if (request.keys.empty()) throw FitInputError("--fit: expected at least one config key");
  if (request.keys.size() > kMaxKeys) throw FitInputError("--fit: at most " + std::to_string(kMaxKeys) + " keys");
  if (request.max_iterations < 1) throw FitInputError("--max-iterations: expected at least 1");

  Patient<double> base;
  base.plant = scenario.loop.plant;
  base.stimulator = scenario.plant_stimulator;
  std::vector<Field> fields;
  for (const std::string& key : request.keys) {
    const auto it = std::find_if(std::begin(kKeys), std::end(kKeys), [&key](const KeyInfo& k) { return key == k.key; });
    if (it == std::end(kKeys)) {
      std::string list;
      for (const KeyInfo& k : kKeys) list += (list.empty() ? "" : ", ") + std::string(k.key);
      throw FitInputError("--fit " + key + ": not a fittable key; expected one of " + list);
    }
    if (std::find(fields.begin(), fields.end(), it->field) != fields.end())
      throw FitInputError("--fit " + key + ": given twice");
    Patient<double> start = base;
    if (!(field_of(start, it->field) != 0.0))
      throw FitInputError("--fit " + key + ": BASE's value is 0; the fit scales its start value, so give a start != 0");
    fields.push_back(it->field);
  }
  const std::size_t n_keys = fields.size();

  std::vector<Trial> trials, held_out;
  for (const std::string& f : request.trials) trials.push_back(read_trial(f, scenario.rate_hz));
  for (const std::string& f : request.validate) held_out.push_back(read_trial(f, scenario.rate_hz));

  const double dt_s = 1.0 / scenario.rate_hz;
  const std::uint32_t substeps = scenario.loop.substeps;
  // The search (stages 1-3) integrates with fewer substeps when that is as
  // good to far below the noise; a last LM pass at BASE's substeps (a step
  // or two from there) gives the optimum and the covariance, so the result
  // is BASE's integration's (docs/identification.md, "Speed").
  const std::pair<std::uint32_t, double> chosen = search_substeps(trials, base, fields, dt_s, substeps);
  const std::uint32_t coarse_substeps = chosen.first;
  report.substeps = substeps;
  report.search_substeps = coarse_substeps;
  report.search_error_deg = chosen.second;
  const std::vector<double> q0(n_keys, 0.0);
  std::vector<double> q = q0;

  // Ceres reports through glog; its messages (e.g. a rank-deficient
  // covariance) become the report's warnings instead of stderr lines.
  FLAGS_minloglevel = 3;  // fatal only
  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = request.max_iterations;
  // Far below what the data can tell (relative 1-sigma ~1e-4 at best), so a
  // converged fit has stopped moving for good.
  options.function_tolerance = 1e-10;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-8;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;

  // A saturation current above every recorded current cannot be told from a
  // stronger muscle (only their ratio is seen), and there LM has been seen to
  // drift into a false minimum. When the trials reach BASE's I_s, the fit
  // keeps I_s at or below their largest current.
  double max_current_mA = 0;
  for (const Trial& tr : trials)
    for (const double i : tr.current_mA) max_current_mA = std::max(max_current_mA, i);
  const double saturation_start_mA = base.stimulator.saturation_current_mA;
  const auto upper_bound = [&](Field f) {
    if (f == Field::saturation_current_mA && max_current_mA >= saturation_start_mA)
      return std::min(kMaxLogStep, std::log(max_current_mA / saturation_start_mA));
    return kMaxLogStep;
  };
  // One residual block per trial on the parameter vector `x` of the keys
  // `use_fields`, the other keys at `use_base`'s values.
  const auto build = [&](ceres::Problem& problem, const std::vector<Trial>& use, const std::vector<Field>& use_fields,
                         std::vector<double>& x, std::uint32_t steps, const Patient<double>& use_base) {
    std::size_t n = 0;
    for (const Trial& tr : use) {
      auto* cost = new ceres::DynamicAutoDiffCostFunction<TrialResidual, kJetStride>(
          new TrialResidual{&tr, &use_base, &use_fields, dt_s, steps});
      cost->AddParameterBlock(static_cast<int>(x.size()));
      cost->SetNumResiduals(static_cast<int>(tr.theta_deg.size() - 1));
      problem.AddResidualBlock(cost, nullptr, x.data());
      n += tr.theta_deg.size() - 1;
    }
    for (std::size_t i = 0; i < x.size(); ++i) {
      problem.SetParameterLowerBound(x.data(), static_cast<int>(i), kOffset - kMaxLogStep);
      problem.SetParameterUpperBound(x.data(), static_cast<int>(i), kOffset + upper_bound(use_fields[i]));
    }
    return n;
  };
  // Continuation. The start (BASE) may be far from the patient, and fitted
  // on everything at once LM has been seen to settle in a local minimum
  // (saturation_current_mA above every recorded current, where only its
  // ratio to the strength is seen, and recovery_tau_s at its bound). So:
  // stage 1 fits the first half of each trial with saturation_current_mA and
  // recovery_tau_s held at their starts (that half has no rest after
  // stimulation and, in the protocol, no saturating current, so it cannot
  // inform them); stage 2 adds the whole trials and saturation_current_mA,
  // still holding recovery_tau_s (free, it ran to its bound while the
  // strength settled); stage 3 fits every key from there.
  std::vector<Trial> halves = trials;
  for (Trial& tr : halves) {
    const std::size_t n = std::max<std::size_t>(2, tr.theta_deg.size() / 2);
    tr.theta_deg.resize(n);
    tr.current_mA.resize(n);
    tr.torque_Nm.resize(n);
  }
  // Stages 1 and 2: a subset of the keys (held: left at the current values).
  int stage_iterations = 0, stage_evaluations = 0;
  const auto stage = [&](const std::vector<Trial>& use, const std::vector<Field>& held) {
    std::vector<Field> free_fields;
    for (const Field f : fields)
      if (std::find(held.begin(), held.end(), f) == held.end()) free_fields.push_back(f);
    if (free_fields.empty()) return;
    // The held keys enter as their current values through a shifted BASE.
    Patient<double> shifted = base;
    for (std::size_t i = 0; i < n_keys; ++i) {
      if (std::find(held.begin(), held.end(), fields[i]) == held.end()) continue;
      field_of(shifted, fields[i]) *= std::exp(q[i]);
    }
    std::vector<double> x;
    for (std::size_t i = 0; i < n_keys; ++i)
      if (std::find(held.begin(), held.end(), fields[i]) == held.end()) x.push_back(q[i] + kOffset);
    ceres::Problem problem;
    static_cast<void>(build(problem, use, free_fields, x, coarse_substeps, shifted));
    // Only a start for the next stage: a coarse optimum is enough.
    ceres::Solver::Options coarse = options;
    coarse.function_tolerance = 1e-6;
    coarse.parameter_tolerance = 1e-5;
    ceres::Solver::Summary summary;
    ceres::Solve(coarse, &problem, &summary);
    stage_iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
    stage_evaluations += summary.num_residual_evaluations + summary.num_jacobian_evaluations;
    for (std::size_t i = 0, j = 0; i < n_keys; ++i)
      if (std::find(held.begin(), held.end(), fields[i]) == held.end()) q[i] = x[j++] - kOffset;
  };
  stage(halves, {Field::saturation_current_mA, Field::recovery_tau_s});
  stage(trials, {Field::recovery_tau_s});
  std::vector<double> z(n_keys);
  for (std::size_t i = 0; i < n_keys; ++i) z[i] = q[i] + kOffset;
  if (coarse_substeps < substeps) {
    // Stage 3 with the search's substeps, full tolerance; the pass below polishes.
    ceres::Problem search;
    static_cast<void>(build(search, trials, fields, z, coarse_substeps, base));
    ceres::Solver::Summary summary;
    ceres::Solve(options, &search, &summary);
    stage_iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
    stage_evaluations += summary.num_residual_evaluations + summary.num_jacobian_evaluations;
  }
  ceres::Problem problem;
  const std::size_t n_residuals = build(problem, trials, fields, z, substeps, base);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (std::size_t i = 0; i < n_keys; ++i) q[i] = z[i] - kOffset;
  report.converged = summary.termination_type == ceres::CONVERGENCE;
  report.termination = summary.message;
  report.iterations = stage_iterations + summary.num_successful_steps + summary.num_unsuccessful_steps;
  report.evaluations = stage_evaluations + summary.num_residual_evaluations + summary.num_jacobian_evaluations;

  // 1-σ: (JᵀJ)⁻¹ scaled by the residual variance (Ceres assumes unit-variance residuals).
  const double dof = static_cast<double>(n_residuals > n_keys ? n_residuals - n_keys : 1);
  const double variance = 2.0 * summary.final_cost / dof;
  std::vector<double> cov(n_keys * n_keys, std::numeric_limits<double>::quiet_NaN());
  {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.num_threads = 1;
    ceres::Covariance covariance(co);
    const std::vector<std::pair<const double*, const double*>> blocks{{z.data(), z.data()}};
    if (covariance.Compute(blocks, &problem)) {
      covariance.GetCovarianceBlock(z.data(), z.data(), cov.data());
      for (double& c : cov) c *= variance;
    } else {
      report.warnings.push_back("the Jacobian at the optimum is rank deficient: some fitted keys are not "
                                "identifiable from these trials (no 1-sigma)");
    }
  }
  const Patient<double> fitted = patient_at(base, fields, q.data());
  for (std::size_t i = 0; i < n_keys; ++i) {
    FitParameter p;
    p.key = request.keys[i];
    Patient<double> start = base;
    p.start = field_of(start, fields[i]);
    p.value = p.start * std::exp(q[i]);
    const double sigma_q = std::sqrt(cov[i * n_keys + i]);
    p.sigma = std::abs(p.value) * sigma_q;  // value = start·e^q: dvalue = value·dq
    p.rel_sigma = sigma_q;
    report.parameters.push_back(p);
  }
  report.correlation.assign(n_keys, std::vector<double>(n_keys, std::numeric_limits<double>::quiet_NaN()));
  for (std::size_t i = 0; i < n_keys; ++i)
    for (std::size_t j = 0; j < n_keys; ++j)
      report.correlation[i][j] = cov[i * n_keys + j] / std::sqrt(cov[i * n_keys + i] * cov[j * n_keys + j]);

  // Residual statistics at the optimum, and the same trials with BASE's values.
  Residuals all;
  const std::size_t block = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(kBlockS * scenario.rate_hz)));
  report.block_s = static_cast<double>(block) * dt_s;
  const auto trial_result = [&](const Trial& tr, Residuals* pool) {
    FitTrialResult r;
    r.file = tr.file;
    r.rows = tr.theta_deg.size();
    bool finite = true;
    const Residuals at_fit = residuals_at(tr, base, fields, q, dt_s, substeps, block, finite);
    r.rms_deg = finite ? std::sqrt(at_fit.sum_sq / static_cast<double>(at_fit.n)) : std::numeric_limits<double>::quiet_NaN();
    if (pool != nullptr) {
      pool->sum_sq += at_fit.sum_sq;
      pool->lag_sum += at_fit.lag_sum;
      pool->n += at_fit.n;
      pool->block_sum_sq += at_fit.block_sum_sq;
      pool->block_lag_sum += at_fit.block_lag_sum;
      pool->blocks += at_fit.blocks;
    }
    const Residuals at_start = residuals_at(tr, base, fields, q0, dt_s, substeps, block, finite);
    r.start_rms_deg =
        finite ? std::sqrt(at_start.sum_sq / static_cast<double>(at_start.n)) : std::numeric_limits<double>::quiet_NaN();
    return r;
  };
  for (const Trial& tr : trials) report.trials.push_back(trial_result(tr, &all));
  for (const Trial& tr : held_out) report.validate.push_back(trial_result(tr, nullptr));
  report.residual_rms_deg = all.n > 0 ? std::sqrt(all.sum_sq / static_cast<double>(all.n)) : 0.0;
  report.residual_lag1 = all.sum_sq > 0 ? all.lag_sum / all.sum_sq : 0.0;
  report.residual_lag1_blocks = all.block_sum_sq > 0 ? all.block_lag_sum / all.block_sum_sq : 0.0;
  report.blocks = all.blocks;

  // What the data cannot tell, and what the residuals say about the model.
  if (!report.converged) report.warnings.push_back("no convergence: " + report.termination);
  for (std::size_t i = 0; i < n_keys; ++i) {
    const FitParameter& p = report.parameters[i];
    if (q[i] <= -kMaxLogStep + 1e-9 || q[i] >= upper_bound(fields[i]) - 1e-9)
      report.warnings.push_back(p.key + ": at the fit's bound (" + fmt(p.value) +
                                "; a third to 3 times BASE's value, I_s at most the largest recorded current): "
                                "the optimum may lie beyond it");
    if (p.rel_sigma > 0.2)
      report.warnings.push_back(p.key + ": relative 1-sigma " + fixed(100 * p.rel_sigma, 3) +
                                " % > 20 %: the trials hardly inform it");
    for (std::size_t j = i + 1; j < n_keys; ++j)
      if (std::abs(report.correlation[i][j]) > 0.95)
        report.warnings.push_back(p.key + " and " + report.parameters[j].key + ": correlation " +
                                  fixed(report.correlation[i][j], 4) + ": the trials cannot tell them apart");
  }
  // Not white: the rule, lag-1 autocorrelation above 0.5, on the
  // residual's 0.1 s means. Per row, a 0.3 deg sensor's white noise swamps a
  // model error (smooth over the model's ~0.2 s time constants) that LM
  // leaves at a fraction of the noise, and the lag-1 reads that fraction
  // (0.28 for the issue's own mismatch case); block means keep the model
  // error and cut the noise's variance by the block's rows (10 at 100 Hz).
  // White noise gives 0 +- 1/sqrt(blocks) (docs/identification.md).
  const double white_spread = 1.0 / std::sqrt(static_cast<double>(std::max<std::size_t>(all.blocks, 1)));
  if (report.residual_lag1_blocks > 0.5)
    report.warnings.push_back("residuals not white: lag-1 autocorrelation of the " + fixed(report.block_s, 3) +
                              " s means " + fixed(report.residual_lag1_blocks, 3) + " > 0.5 (white noise: 0 +- " +
                              fixed(white_spread, 2) +
                              "): a model or protocol mismatch (a key left out of --fit may be wrong)");
  const double threshold_mA = fitted.stimulator.threshold_current_mA;
  for (const Trial& tr : trials) {
    const auto above = std::count_if(tr.current_mA.begin(), tr.current_mA.end(), [&](double i) { return i > threshold_mA; });
    if (above == 0)
      report.warnings.push_back(tr.file + ": never stimulates above the threshold (" + fixed(threshold_mA, 4) +
                                " mA): it cannot inform the muscle");
    else if (static_cast<std::size_t>(above) == tr.current_mA.size())
      report.warnings.push_back(tr.file + ": never rests (the current is above the threshold on every row): "
                                "it cannot inform recovery or the passive knee");
  }
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return report;
}

}  // namespace kneectl
