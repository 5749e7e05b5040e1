// knee_fit's library (issue 21, docs/identification.md): learns a patient's
// plant parameters from recorded trials. Each trial's recorded current and
// motor torque drive the header-only plant open loop (replay), from the
// trial's first angle at rest; Ceres' Levenberg–Marquardt fits the chosen
// config keys to the recorded θ, with derivatives by automatic
// differentiation (ceres::Jet through KneePlant<Scalar>), and
// ceres::Covariance gives their 1-σ and correlations at the optimum.
// Used by apps/knee_fit.cpp and the Python module (kneectl.fit). Not
// real-time code: it allocates and throws.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace kneectl {

// Bad input (a trial, a key, the base config): what() is the one line,
// `A.csv:17: theta_deg: expected a finite number, got "nan"`. knee_fit exits 3.
class FitInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FitRequest {
  std::string config_path;                // BASE.yaml
  std::vector<std::string> trials;        // fitted
  std::vector<std::string> keys;          // --fit, config key paths (plant.*, plant.muscle.strength)
  std::vector<std::string> validate;      // held out: RMS only
  int max_iterations = 100;               // LM iterations per stage (--max-iterations); a cap hit is exit 4
};

struct FitParameter {
  std::string key;
  double value = 0;      // fitted
  double start = 0;      // BASE's value (1 for plant.muscle.strength)
  double sigma = 0;      // 1-σ, from the Jacobian at the optimum (NaN when it cannot be had)
  double rel_sigma = 0;  // sigma / |value|
};

struct FitTrialResult {
  std::string file;
  std::size_t rows = 0;
  double rms_deg = 0;        // θ model − θ recorded, fitted parameters
  double start_rms_deg = 0;  // the same with BASE's parameters
};

struct FitReport {
  std::string config_path;
  std::vector<FitParameter> parameters;
  std::vector<std::vector<double>> correlation;  // parameters × parameters (NaN when unavailable)
  double residual_rms_deg = 0;        // over every fitted trial's rows after the first
  double residual_lag1 = 0;           // lag-1 autocorrelation of those residuals, per row (within each trial)
  // The same of the residual's means over 0.1 s blocks (within each trial):
  // the "residuals not white" warning's figure (docs/identification.md).
  double residual_lag1_blocks = 0;
  double block_s = 0;                 // the block length (whole ticks of BASE's rate)
  std::size_t blocks = 0;             // how many blocks (white noise: 0 +- 1/sqrt(blocks))
  std::vector<FitTrialResult> trials;
  std::vector<FitTrialResult> validate;
  int iterations = 0;
  int evaluations = 0;  // residual + Jacobian evaluations
  std::uint32_t search_substeps = 0;  // RK4 substeps of the search (error-controlled, <= BASE's)
  std::uint32_t substeps = 0;         // BASE's: the optimum and its covariance
  double search_error_deg = 0;        // max |θ| gap, search vs BASE's substeps, at the start
  double wall_time_s = 0;
  bool converged = false;
  std::string termination;  // Ceres' message
  std::vector<std::string> warnings;
};

// The keys --fit accepts (every other plant key stays at BASE's value).
[[nodiscard]] const std::vector<std::string>& fittable_keys();

// Throws FitInputError (bad trial, key or count) or ConfigError (BASE).
[[nodiscard]] FitReport fit(const FitRequest& request);

// The report as JSON (NaN as null) and as knee_fit's stdout table.
[[nodiscard]] std::string report_json(const FitReport& report);
[[nodiscard]] std::string report_text(const FitReport& report);

// patient.yaml: `extends:` BASE relative to out_path's directory, then the
// fitted keys under plant.* and controller.model.* (strength as scaled c0–c2).
[[nodiscard]] std::string patient_yaml(const FitReport& report, const std::string& out_path);

// The number texts of the reports and warnings (fit_report.cpp): the
// shortest round-trip form, and %.<digits>g; "nan" for a non-finite value.
namespace fit_text {
[[nodiscard]] std::string fmt(double v);
[[nodiscard]] std::string fixed(double v, int digits);
}  // namespace fit_text

}  // namespace kneectl
