// knee_fit's outputs from a FitReport: the JSON report (--report-json), the
// text report on stdout, and the fitted patient as a config that extends
// BASE (--out). Split from fit.cpp, which holds the fit itself.
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "config/config_loader.hpp"
#include "sim/fit.hpp"

namespace kneectl {

std::string fit_text::fmt(double v) {
  if (!std::isfinite(v)) return "nan";
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

std::string fit_text::fixed(double v, int digits) {
  if (!std::isfinite(v)) return "nan";
  std::array<char, 64> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*g", digits, v);
  return buf.data();
}

namespace {

using fit_text::fixed;
using fit_text::fmt;

std::string json_number(double v) { return std::isfinite(v) ? fmt(v) : "null"; }

std::string json_string(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      std::array<char, 8> buf{};
      std::snprintf(buf.data(), buf.size(), "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf.data();
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

std::string report_json(const FitReport& r) {
  std::string o = "{\n  \"config\": " + json_string(r.config_path) + ",\n  \"parameters\": [";
  for (std::size_t i = 0; i < r.parameters.size(); ++i) {
    const FitParameter& p = r.parameters[i];
    o += std::string(i ? "," : "") + "\n    {\"key\": " + json_string(p.key) + ", \"value\": " + json_number(p.value) +
         ", \"start\": " + json_number(p.start) + ", \"sigma\": " + json_number(p.sigma) +
         ", \"rel_sigma\": " + json_number(p.rel_sigma) + "}";
  }
  o += "\n  ],\n  \"correlation\": [";
  for (std::size_t i = 0; i < r.correlation.size(); ++i) {
    o += std::string(i ? "," : "") + "\n    [";
    for (std::size_t j = 0; j < r.correlation[i].size(); ++j) o += (j ? ", " : "") + json_number(r.correlation[i][j]);
    o += "]";
  }
  o += "\n  ],\n  \"residual_rms_deg\": " + json_number(r.residual_rms_deg) +
       ",\n  \"residual_lag1_autocorrelation\": " + json_number(r.residual_lag1) +
       ",\n  \"residual_block_s\": " + json_number(r.block_s) + ",\n  \"residual_blocks\": " + std::to_string(r.blocks) +
       ",\n  \"residual_block_lag1_autocorrelation\": " + json_number(r.residual_lag1_blocks) + ",\n";
  const auto trials = [&o](const char* name, const std::vector<FitTrialResult>& list) {
    o += std::string("  \"") + name + "\": [";
    for (std::size_t i = 0; i < list.size(); ++i)
      o += std::string(i ? "," : "") + "\n    {\"file\": " + json_string(list[i].file) +
           ", \"rows\": " + std::to_string(list[i].rows) + ", \"rms_deg\": " + json_number(list[i].rms_deg) +
           ", \"start_rms_deg\": " + json_number(list[i].start_rms_deg) + "}";
    o += list.empty() ? "],\n" : "\n  ],\n";
  };
  trials("trials", r.trials);
  trials("validate", r.validate);
  o += "  \"iterations\": " + std::to_string(r.iterations) + ",\n  \"evaluations\": " + std::to_string(r.evaluations) +
       ",\n  \"search_substeps\": " + std::to_string(r.search_substeps) + ",\n  \"substeps\": " +
       std::to_string(r.substeps) + ",\n  \"search_error_deg\": " + json_number(r.search_error_deg) +
       ",\n  \"wall_time_s\": " + json_number(r.wall_time_s) + ",\n  \"converged\": " +
       (r.converged ? "true" : "false") + ",\n  \"termination\": " + json_string(r.termination) +
       ",\n  \"warnings\": [";
  for (std::size_t i = 0; i < r.warnings.size(); ++i) o += std::string(i ? "," : "") + "\n    " + json_string(r.warnings[i]);
  o += r.warnings.empty() ? "]\n}\n" : "\n  ]\n}\n";
  return o;
}

std::string report_text(const FitReport& r) {
  std::string o = "knee_fit: " + r.config_path + ": " + std::to_string(r.parameters.size()) + " keys from " +
                  std::to_string(r.trials.size()) + " trial(s), " + (r.converged ? "converged" : "NOT converged") +
                  " after " + std::to_string(r.iterations) + " iterations (" + std::to_string(r.evaluations) +
                  " evaluations), " + fixed(r.wall_time_s, 3) + " s\n";
  std::array<char, 256> line{};
  std::snprintf(line.data(), line.size(), "  %-3s %-40s %14s %14s %12s %9s\n", "#", "key", "value", "start", "1-sigma",
                "rel");
  o += line.data();
  for (std::size_t i = 0; i < r.parameters.size(); ++i) {
    const FitParameter& p = r.parameters[i];
    std::snprintf(line.data(), line.size(), "  %-3zu %-40s %14.8g %14.8g %12.4g %8.4f%%\n", i, p.key.c_str(), p.value,
                  p.start, p.sigma, 100 * p.rel_sigma);
    o += line.data();
  }
  o += "  correlation (row/column = # above):\n";
  for (std::size_t i = 0; i < r.correlation.size(); ++i) {
    std::snprintf(line.data(), line.size(), "  %-3zu", i);
    o += line.data();
    for (const double c : r.correlation[i]) {
      std::snprintf(line.data(), line.size(), " %6.3f", c);
      o += line.data();
    }
    o += "\n";
  }
  o += "  residual RMS " + fixed(r.residual_rms_deg, 5) + " deg, lag-1 autocorrelation " + fixed(r.residual_lag1, 4) +
       " per row, " + fixed(r.residual_lag1_blocks, 4) + " of the " + fixed(r.block_s, 3) + " s means (" +
       std::to_string(r.blocks) + ")\n";
  for (const FitTrialResult& t : r.trials)
    o += "  trial " + t.file + ": " + std::to_string(t.rows) + " rows, RMS " + fixed(t.rms_deg, 5) + " deg (BASE: " +
         fixed(t.start_rms_deg, 5) + " deg)\n";
  for (const FitTrialResult& t : r.validate)
    o += "  validate " + t.file + ": " + std::to_string(t.rows) + " rows, RMS " + fixed(t.rms_deg, 5) +
         " deg (BASE: " + fixed(t.start_rms_deg, 5) + " deg)\n";
  o += "  warnings:" + std::string(r.warnings.empty() ? " none\n" : "\n");
  for (const std::string& w : r.warnings) o += "  - " + w + "\n";
  return o;
}

std::string patient_yaml(const FitReport& r, const std::string& out_path) {
  namespace fs = std::filesystem;
  const fs::path out_dir = fs::absolute(fs::path(out_path)).parent_path();
  const std::string base = fs::absolute(fs::path(r.config_path)).lexically_normal().lexically_relative(out_dir).generic_string();
  // section → (leaf, value, comment), in the plant's order.
  std::map<std::string, std::vector<std::array<std::string, 3>>> sections;
  const char* order[] = {"shank", "passive", "muscle", "stimulator"};
  double strength = 1.0, strength_sigma = std::numeric_limits<double>::quiet_NaN();
  for (const FitParameter& p : r.parameters) {
    if (p.key == "plant.muscle.strength") {
      strength = p.value;
      strength_sigma = p.sigma;
      continue;
    }
    const std::string rest = p.key.substr(std::string("plant.").size());
    const std::size_t dot = rest.find('.');
    sections[rest.substr(0, dot)].push_back({rest.substr(dot + 1), fmt(p.value),
                                             "start " + fmt(p.start) + ", 1-sigma " + fixed(p.sigma, 3)});
  }
  if (strength != 1.0 || !std::isnan(strength_sigma)) {
    // The strength is a fit-only factor: the file carries the scaled c0–c2
    // (times any c0–c2 fitted alongside, as the replay multiplies them).
    const Scenario s = load_scenario(r.config_path, {});
    const MuscleParams<double>& m = s.loop.plant.muscle;
    double c[3] = {m.c0, m.c1, m.c2};
    for (const FitParameter& p : r.parameters) {
      if (p.key == "plant.muscle.c0") c[0] = p.value;
      if (p.key == "plant.muscle.c1") c[1] = p.value;
      if (p.key == "plant.muscle.c2") c[2] = p.value;
    }
    auto& muscle = sections["muscle"];
    for (int i = 0; i < 3; ++i) {
      const std::string leaf = "c" + std::to_string(i);
      std::erase_if(muscle, [&leaf](const auto& e) { return e[0] == leaf; });
      muscle.push_back({leaf, fmt(c[i] * strength), "strength " + fmt(strength) + " (1-sigma " + fixed(strength_sigma, 3) +
                                                        ") x " + fmt(c[i])});
    }
  }
  std::string o = "# Fitted by knee_fit (issue 21, docs/identification.md) from:";
  for (const FitTrialResult& t : r.trials) o += " " + t.file;
  o += "\n# residual RMS " + fixed(r.residual_rms_deg, 4) + " deg, lag-1 autocorrelation " +
       fixed(r.residual_lag1, 3) + " (" + fixed(r.block_s, 3) + " s means: " + fixed(r.residual_lag1_blocks, 3) + ")" + (r.warnings.empty() ? ", no warnings" : ", " + std::to_string(r.warnings.size()) + " warning(s) (see the report)") +
       ".\n# The fitted keys are the patient (plant.*) and the controller's model of it\n"
       "# (controller.model.*); every other key is the base file's.\nextends: " +
       base + "\n";
  const auto write = [&](const std::string& indent, bool comments) {
    for (const char* sec : order) {
      const auto it = sections.find(sec);
      if (it == sections.end()) continue;
      o += indent + sec + ":\n";
      for (const auto& [leaf, value, comment] : it->second)
        o += indent + "  " + leaf + ": " + value + (comments ? "    # " + comment : std::string()) + "\n";
    }
  };
  o += "plant:\n";
  write("  ", true);
  o += "controller:\n  model:\n";
  write("    ", false);
  return o;
}

}  // namespace kneectl
