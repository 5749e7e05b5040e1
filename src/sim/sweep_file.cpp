// Reading a sweep file (docs/sweep.md): the YAML of seed, samples and the
// parameters' grids and distributions, checked key by key; a problem is one
// SweepError "file:line: key path: problem". The draws and the runs are in
// sweep.cpp.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "config/text_format.hpp"
#include "sim/sweep.hpp"

namespace kneectl {

namespace {

// load_sweep() refuses min/max bounds that keep less than this share of a
// distribution (draws outside are redrawn, at most 10,000 times: sweep.cpp).
constexpr double kMinMass = 0.01;

class SweepReader {
 public:
  SweepReader(std::string source, const SweepLimits& limits) : source_(std::move(source)), limits_(limits) {}

  [[noreturn]] void fail(const YAML::Node* node, const std::string& path, const std::string& problem) const {
    std::string out = source_;
    if (node != nullptr && !node->Mark().is_null() && node->Mark().line >= 0)
      out += ":" + std::to_string(node->Mark().line + 1);
    if (!path.empty()) out += ": " + path;
    out += ": " + problem;
    for (char& c : out)
      if (c == '\n' || c == '\r') c = ' ';
    throw SweepError(out);
  }

  SweepSpec read(const std::string& text) {
    if (text.size() > limits_.max_file_bytes)
      fail(nullptr, "", "is larger than the " + std::to_string(limits_.max_file_bytes) + "-byte limit for a sweep file");
    YAML::Node root;
    try {
      // All documents, so a second one is an error rather than silently
      // ignored; the file is at most max_file_bytes, so this is bounded.
      const std::vector<YAML::Node> documents = YAML::LoadAll(text);
      if (documents.size() > 1)
        fail(&documents[1], "", "a second YAML document; a sweep file holds one");
      if (!documents.empty()) root = documents[0];
    } catch (const YAML::Exception& e) {
      std::string out = source_;
      if (!e.mark.is_null() && e.mark.line >= 0) out += ":" + std::to_string(e.mark.line + 1);
      throw SweepError(out + ": not valid YAML: " + printable_text(e.msg));
    }
    if (!root.IsMap()) fail(&root, "", "expected a mapping with seed, samples and parameters");
    SweepSpec spec;
    spec.source = source_;
    std::set<std::string> seen;
    const YAML::Node* parameters = nullptr;
    YAML::Node parameters_node, samples_node;
    for (const auto& kv : root) {
      const std::string name = scalar_key(kv.first, "");
      if (!seen.insert(name).second) fail(&kv.first, name, "duplicate key");
      if (name == "seed") {
        spec.seed = count(kv.second, "seed", std::numeric_limits<std::uint64_t>::max());
      } else if (name == "samples") {
        samples_node = kv.second;
        spec.samples = count(kv.second, "samples", limits_.max_scenarios);
        if (spec.samples == 0) fail(&kv.second, "samples", "expected a whole number >= 1, got 0");
      } else if (name == "parameters") {
        parameters_node = kv.second;
        parameters = &parameters_node;
      } else {
        fail(&kv.first, name, "unknown key; valid keys at the top level: seed, samples, parameters");
      }
    }
    if (parameters == nullptr) fail(nullptr, "parameters", "required key is missing");
    if (!parameters->IsMap() || parameters->size() == 0)
      fail(parameters, "parameters", "expected a mapping of config key paths to {grid|normal|uniform|lognormal: ...}");
    if (parameters->size() > limits_.max_parameters)
      fail(parameters, "parameters", "more than " + std::to_string(limits_.max_parameters) + " parameters");
    std::set<std::string> keys;
    bool random = false;
    for (const auto& kv : *parameters) {
      SweepParameter p = parameter(kv.first, kv.second);
      if (!keys.insert(p.key).second) fail(&kv.first, "parameters." + p.key, "duplicate key");
      if (p.distribution == Distribution::grid) {
        if (spec.grid_points > limits_.max_scenarios / p.grid.size())
          fail(&kv.second, "parameters." + p.key,
               "the grid has more than " + std::to_string(limits_.max_scenarios) + " points (the scenario limit)");
        spec.grid_points *= p.grid.size();
      } else {
        random = true;
      }
      spec.parameters.push_back(std::move(p));
    }
    if (!random && spec.samples > 1)
      fail(&samples_node, "samples",
           "expected 1 (or no samples key) when no parameter is drawn at random: the draws would be identical");
    if (spec.grid_points > limits_.max_scenarios / spec.samples)
      fail(spec.samples > 1 ? &samples_node : nullptr, "samples",
           "grid points x samples = " + std::to_string(spec.grid_points) + " x " + std::to_string(spec.samples) +
               " is more than the limit of " + std::to_string(limits_.max_scenarios) + " scenarios");
    return spec;
  }

 private:
  std::string scalar_key(const YAML::Node& key, const std::string& prefix) const {
    if (!key.IsScalar()) fail(&key, prefix, "expected a key name, got a collection as a key");
    return key.Scalar();
  }

  std::uint64_t count(const YAML::Node& node, const std::string& path, std::uint64_t max) const {
    const std::string expected = "expected a whole number in [0, " + std::to_string(max) + "]";
    if (!node.IsScalar()) fail(&node, path, expected);
    const std::string& t = node.Scalar();
    std::uint64_t v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec != std::errc{} || ptr != t.data() + t.size() || v > max)
      fail(&node, path, expected + ", got \"" + t.substr(0, 60) + "\"");
    return v;
  }

  double number(const YAML::Node& node, const std::string& path) const {
    if (!node.IsDefined() || node.IsNull()) fail(&node, path, "expected a finite number, got no value");
    if (!node.IsScalar()) fail(&node, path, "expected a finite number, got a collection");
    std::string_view t = node.Scalar();
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec != std::errc{} || ptr != t.data() + t.size() || !std::isfinite(v))
      fail(&node, path, "expected a finite number, got \"" + node.Scalar().substr(0, 60) + "\"");
    return v;
  }

  // {name: {field: number, ...}} with exactly these fields.
  std::array<double, 2> pair_of(const YAML::Node& node, const std::string& path, const char* f1, const char* f2) const {
    if (!node.IsMap()) fail(&node, path, std::string("expected a mapping {") + f1 + ": ..., " + f2 + ": ...}");
    std::array<double, 2> out{};
    std::array<bool, 2> have{};
    for (const auto& kv : node) {
      const std::string name = scalar_key(kv.first, path);
      if (name != f1 && name != f2)
        fail(&kv.first, path + "." + name, std::string("unknown key; valid keys: ") + f1 + ", " + f2);
      const std::size_t i = name == f1 ? 0 : 1;
      if (have[i]) fail(&kv.first, path + "." + name, "duplicate key");
      have[i] = true;
      out[i] = number(kv.second, path + "." + name);
    }
    if (!have[0]) fail(&node, path + "." + f1, "required key is missing");
    if (!have[1]) fail(&node, path + "." + f2, "required key is missing");
    return out;
  }
  // A distribution's two numbers (f1, f2 of `node`) into p.a, p.b: one more
  // distribution given for the parameter (`kinds`).
  std::array<double, 2> two_numbers(SweepParameter& p, int& kinds, Distribution d, const YAML::Node& node,
                                    const std::string& path, const char* f1, const char* f2) const {
    ++kinds;
    p.distribution = d;
    const std::array<double, 2> ab = pair_of(node, path, f1, f2);
    p.a = ab[0];
    p.b = ab[1];
    return ab;
  }


  static double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

  SweepParameter parameter(const YAML::Node& key, const YAML::Node& value) const {
    SweepParameter p;
    p.key = scalar_key(key, "parameters");
    const std::string path = "parameters." + p.key;
    p.line = key.Mark().is_null() ? 0 : static_cast<std::size_t>(key.Mark().line + 1);
    if (!value.IsMap())
      fail(&value, path, "expected a mapping with one of grid, normal, uniform, lognormal (and optional min, max)");
    int kinds = 0;
    std::set<std::string> seen;
    const YAML::Node* min_node = nullptr;
    YAML::Node min_n, max_n;
    for (const auto& kv : value) {
      const std::string name = scalar_key(kv.first, path);
      const std::string sub = path + "." + name;
      if (!seen.insert(name).second) fail(&kv.first, sub, "duplicate key");
      if (name == "grid") {
        ++kinds;
        p.distribution = Distribution::grid;
        if (!kv.second.IsSequence() || kv.second.size() == 0)
          fail(&kv.second, sub, "expected a non-empty list of values, e.g. [0.9, 0.95]");
        if (kv.second.size() > limits_.max_grid_values)
          fail(&kv.second, sub, "more than " + std::to_string(limits_.max_grid_values) + " values");
        std::set<std::string> values;
        for (const YAML::Node& v : kv.second) {
          if (!v.IsScalar()) fail(&v, sub, "expected single values in the list, got a collection");
          if (!values.insert(v.Scalar()).second) fail(&v, sub, "the value \"" + v.Scalar().substr(0, 60) + "\" is listed twice");
          p.grid.push_back(v.Scalar());
        }
      } else if (name == "normal") {
        const auto [mean, sd] = two_numbers(p, kinds, Distribution::normal, kv.second, sub, "mean", "sd");
        if (!(sd > 0)) fail(&kv.second, sub + ".sd", "expected a finite number > 0, got " + shortest_text(sd));
      } else if (name == "uniform") {
        const auto [lo, hi] = two_numbers(p, kinds, Distribution::uniform, kv.second, sub, "min", "max");
        if (!(hi > lo)) fail(&kv.second, sub + ".max", "expected a number > min (" + shortest_text(lo) + ")");
      } else if (name == "lognormal") {
        const auto [median, sigma] = two_numbers(p, kinds, Distribution::lognormal, kv.second, sub, "median", "sigma");
        if (!(median > 0)) fail(&kv.second, sub + ".median", "expected a finite number > 0, got " + shortest_text(median));
        if (!(sigma > 0)) fail(&kv.second, sub + ".sigma", "expected a finite number > 0, got " + shortest_text(sigma));
      } else if (name == "min") {
        p.min = number(kv.second, sub);
        min_n = kv.second;
        min_node = &min_n;
      } else if (name == "max") {
        p.max = number(kv.second, sub);
        max_n = kv.second;
      } else {
        fail(&kv.first, sub, "unknown key; valid keys: grid, normal, uniform, lognormal, min, max");
      }
    }
    if (kinds != 1)
      fail(&value, path, kinds == 0 ? "expected one of grid, normal, uniform, lognormal"
                                    : "expected only one of grid, normal, uniform, lognormal");
    if (p.min && p.max && !(*p.max > *p.min))
      fail(&max_n, path + ".max", "expected a number > min (" + shortest_text(*p.min) + ")");
    const double lo = p.min.value_or(-std::numeric_limits<double>::infinity());
    const double hi = p.max.value_or(std::numeric_limits<double>::infinity());
    double mass = 1.0;
    switch (p.distribution) {
      case Distribution::grid:
        if (p.min || p.max) {
          for (const std::string& v : p.grid) {
            double x = 0;
            const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
            if (ec != std::errc{} || ptr != v.data() + v.size() || !(x >= lo && x <= hi))
              fail(min_node != nullptr ? min_node : &value, path + ".grid",
                   "the value \"" + v.substr(0, 60) + "\" is not a number within min/max");
          }
        }
        return p;
      case Distribution::normal:
        mass = normal_cdf((hi - p.a) / p.b) - normal_cdf((lo - p.a) / p.b);
        break;
      case Distribution::lognormal:
        mass = normal_cdf((std::log(hi) - std::log(p.a)) / p.b) -
               (lo > 0 ? normal_cdf((std::log(lo) - std::log(p.a)) / p.b) : 0.0);
        break;
      case Distribution::uniform:
        mass = std::max(0.0, std::min(hi, p.b) - std::max(lo, p.a)) / (p.b - p.a);
        break;
    }
    if (!(mass >= kMinMass))
      fail(&value, path, "min/max keep " + shortest_text(mass) + " of the distribution; at least " +
                             shortest_text(kMinMass) + " is needed (draws outside are redrawn)");
    return p;
  }

  std::string source_;
  SweepLimits limits_;
};

// The sweep file (text_format.hpp); a problem is a SweepError "path: problem".
std::string read_sweep_file(const std::string& path, std::size_t max_bytes) {
  TextFile file = read_text_file(path, max_bytes, "sweep file", "sweep file");
  if (!file.problem.empty()) throw SweepError(path + ": " + file.problem);
  return std::move(file.text);
}

}  // namespace

SweepSpec load_sweep_text(const std::string& text, const std::string& source_name, const SweepLimits& limits) {
  return SweepReader(source_name, limits).read(text);
}

SweepSpec load_sweep(const std::string& path, const SweepLimits& limits) {
  return load_sweep_text(read_sweep_file(path, limits.max_file_bytes), path, limits);
}

}  // namespace kneectl
