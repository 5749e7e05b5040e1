#include "config/config_loader.hpp"
#include "config/config_yaml.hpp"
#include "config/text_format.hpp"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/exceptions.h>
#include <yaml-cpp/mark.h>
#include <yaml-cpp/parser.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <system_error>
#include <utility>

namespace kneectl {

namespace {

using namespace config_detail;
using schema::Key;
using schema::KeyAlias;
using schema::Presence;
using schema::Type;

// Chains of `extends:` are at most this many files long.
constexpr std::size_t kMaxExtendsChain = 8;

// Tick counts must stay exact in a double (t_k = k / rate_hz).
constexpr double kMaxTicks = 9007199254740992.0;  // 2^53
// seconds · rate_hz within this relative distance of an integer is that integer
// (10.0 s · 100 Hz is exact, 0.29 s · 100 Hz is 28.999999999999996).
constexpr double kWholeTickTolerance = 1e-9;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

std::string read_file(const std::string& path, const LoaderLimits& limits);

// The loader: the walk's target (LoaderCore, config_yaml.hpp) plus the typed
// reads, the tables and the scenario assembly (build()).
class Loader : public LoaderCore {
 public:
  Loader(std::string source, const LoaderLimits& limits, std::span<const Key> keys,
         std::span<const KeyAlias> aliases)
      : LoaderCore(std::move(source), limits, keys, aliases) {}

  // ---- structure ------------------------------------------------------------------
  void read_document(const std::string& text) {
    if (const auto bad = text_problem(text)) fail("", bad->first, bad->second);
    Walker walker(*this, Walker::Mode::document, text);
    walker.run();
    if (walker.documents == 0)
      fail("", 0, "the file is empty or only comments; expected a YAML mapping with plant, controller, simulation");
    if (walker.root_null)
      fail("", 0, "the file is an empty YAML document; expected a mapping with plant, controller, simulation");
  }

  void apply(const Override& o) {
    const auto [path, alias] = schema_.resolve(o.key_path);
    if (schema_.is_section(path))
      fail(o.key_path, 0, "is a section, not a value; set one of its keys: " + Schema::list(schema_.children_of(path)),
           true);
    if (!schema_.is_leaf(path)) {
      const std::size_t dot = o.key_path.rfind('.');
      fail(o.key_path, 0,
           schema_.unknown_key_problem(dot == std::string::npos ? "" : o.key_path.substr(0, dot), o.key_path), true);
    }
    if (o.value.size() > limits_.max_override_bytes)
      fail(o.key_path, 0, "value is longer than " + std::to_string(limits_.max_override_bytes) + " bytes", true);
    if (const auto bad = text_problem(o.value)) fail(o.key_path, 0, "value is " + bad->second, true);
    Walker walker(*this, Walker::Mode::single_value, o.value, o.key_path);
    walker.run();
    if (alias != nullptr) warn(o.key_path, 0, "deprecated alias of " + path, true);
    RawValue v = walker.value;
    v.from_override = true;
    v.line = 0;
    if (alias != nullptr) v.written_path = o.key_path;
    values_[path] = std::move(v);
  }

  [[nodiscard]] Scenario build();

  // ---- extends: (read_chain below) --------------------------------------------------
  // A file further up the chain: its values where this file and the nearer
  // ones gave none. `chain` names the files for messages.
  void adopt(Loader& layer, const std::string& chain) {
    for (auto& [path, v] : layer.values_) {
      if (values_.count(path) != 0) continue;
      v.file = layer.source_;
      values_.emplace(path, std::move(v));
    }
    warnings_.insert(warnings_.end(), layer.warnings_.begin(), layer.warnings_.end());
    extends_chain_ = chain;
  }

 private:
  // ---- typed reads ------------------------------------------------------------------
  [[nodiscard]] double to_number(const std::string& path, const RawValue& v, const std::string& expected) const {
    const std::string prefix = "expected " + expected + ", got ";
    if (v.null) fail_at(path, v, prefix + "no value");
    if (!v.plain)
      fail_at(path, v,
              prefix + (v.tag == "!" ? "the quoted string " : "a value tagged " + shown(v.tag) + " ") + in_quotes(v.text));
    std::string_view text = v.text;
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    double out = 0.0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    if (ec == std::errc::result_out_of_range)
      fail_at(path, v, prefix + in_quotes(v.text) + " (out of the range of a double)");
    if (text.empty() || ec != std::errc{} || ptr != text.data() + text.size() || !std::isfinite(out))
      fail_at(path, v, prefix + in_quotes(v.text));
    return out;
  }

  [[nodiscard]] std::uint64_t to_count(const std::string& path, const RawValue& v, const schema::Range& r) const {
    const std::string prefix = "expected a whole number" + (r.text().empty() ? std::string() : " " + r.text()) + ", got ";
    if (v.null) fail_at(path, v, prefix + "no value");
    std::string_view text = v.text;
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    std::uint64_t out = 0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    if (!v.plain || text.empty() || ec != std::errc{} || ptr != text.data() + text.size() ||
        !r.contains(static_cast<double>(out)))
      fail_at(path, v, prefix + in_quotes(v.text));
    return out;
  }

  [[nodiscard]] bool to_flag(const std::string& path, const RawValue& v) const {
    const std::string prefix = "expected true or false, got ";
    if (v.null) fail_at(path, v, prefix + "no value");
    if (v.plain) {
      if (v.text == "true" || v.text == "True" || v.text == "TRUE") return true;
      if (v.text == "false" || v.text == "False" || v.text == "FALSE") return false;
    }
    fail_at(path, v, prefix + in_quotes(v.text));
  }

  [[nodiscard]] int to_choice(const Key& k, const RawValue& v) {
    const std::string path(k.path);
    std::string names;
    for (const schema::Option& o : k.options) names += (names.empty() ? "" : ", ") + std::string(o.name);
    const std::string prefix = "expected one of " + names + ", got ";
    if (v.null) fail_at(path, v, prefix + "no value");
    if (!(v.plain || v.tag == "!")) fail_at(path, v, prefix + "a value tagged " + shown(v.tag));
    std::string_view nearest;
    std::size_t best = std::numeric_limits<std::size_t>::max();
    for (const schema::Option& o : k.options) {
      if (v.text == o.name) return o.value;
      if (!o.alias.empty() && v.text == o.alias) {
        warn(path, v.line, std::string(o.alias) + " is a deprecated alias of " + std::string(o.name), v.from_override);
        return o.value;
      }
      const std::size_t d = edit_distance(std::string_view(v.text).substr(0, 64), o.name);
      if (d < best) {
        best = d;
        nearest = o.name;
      }
    }
    std::string problem = prefix + in_quotes(v.text);
    if (best <= 2) problem += " (did you mean " + std::string(nearest) + "?)";
    fail_at(path, v, problem);
  }

  static std::string expected_number(const schema::Range& r) {
    return "a finite number" + (r.text().empty() ? std::string() : " " + r.text());
  }

  // The value of one row, typed, range-checked, or its default.
  [[nodiscard]] schema::Value read(const Key& k, const Scenario& s, const std::map<std::string_view, schema::Value>& done) {
    const std::string path(k.path);
    schema::Value out;
    const RawValue* v = find(path);
    if (v == nullptr) {
      const Presence& p = k.presence;
      switch (p.kind) {
        case Presence::Kind::required: fail(path, 0, "required key is missing");
        case Presence::Kind::required_if:
          if (p.when(s)) fail(path, 0, "required key is missing (required when " + std::string(p.text) + ")");
          break;
        case Presence::Kind::off: out.present = false; out.number = p.value; return out;  // a plain field takes p.value
        case Presence::Kind::same_as: return done.at(p.text);
        case Presence::Kind::fallback:
          if (k.type == Type::choice) {
            for (const schema::Option& o : k.options)
              if (o.name == p.text) out.choice = o.value;
            return out;
          }
          break;
      }
      out.number = k.type == Type::angle ? p.value * kRadPerDeg : p.value;
      if (k.type == Type::count) out.count = static_cast<std::uint64_t>(p.value);  // a test checks it is in range
      out.flag = p.value != 0.0;
      return out;
    }
    switch (k.type) {
      case Type::number:
      case Type::angle: {
        const std::string expected = expected_number(k.range);
        out.number = to_number(path, *v, expected);
        if (!k.range.contains(out.number)) fail_at(path, *v, "expected " + expected + ", got " + in_quotes(v->text));
        if (k.type == Type::angle) out.number *= kRadPerDeg;
        break;
      }
      case Type::count:
        out.count = to_count(path, *v, k.range);
        out.number = static_cast<double>(out.count);
        break;
      case Type::boolean: out.flag = to_flag(path, *v); break;
      case Type::choice: out.choice = to_choice(k, *v); break;
      case Type::text:
        if (v->null || v->text.empty() || !(v->plain || v->tag == "!")) fail_at(path, *v, "expected a file name, got " + (v->null ? std::string("no value") : in_quotes(v->text)));
        out.text = v->text;
        break;
    }
    return out;
  }

  // The path and text of the file a *_file key names: relative to the file
  // that names it (to the working directory when it comes from --set). A file
  // that cannot be read is an error at the key.
  struct NamedFile {
    std::string path;
    std::string text;
  };
  NamedFile read_named_file(const std::string& key, const RawValue& v, const std::string& named) const {
    namespace fs = std::filesystem;
    const std::string& from = v.file.empty() ? source_ : v.file;
    const fs::path rel(named);
    NamedFile f;
    f.path = v.from_override || rel.is_absolute() ? rel.string()
                                                  : (fs::path(from).parent_path() / rel).lexically_normal().string();
    try {
      f.text = read_file(f.path, limits_);
    } catch (const ConfigError& e) {
      fail_at(key, v, f.path + ": " + e.problem());
    }
    return f;
  }

  // What the reference table and the open-loop table share: each data row
  // (leading blanks dropped, blank lines and # comments skipped) ...
  static bool next_table_row(LineCursor& lines, std::string_view& row) {
    while (lines.next(row)) {
      while (!row.empty() && (row.front() == ' ' || row.front() == '\t')) row.remove_prefix(1);
      if (!row.empty() && row.front() != '#') return true;
    }
    return false;
  }

  // ... and its t_s as a whole tick at simulation.rate_hz, later than the
  // previous row's; `bad` names the row's problem (and throws).
  template <typename Bad>
  static double row_tick(double t_s, double rate_hz, double last_ticks, std::string_view row, const Bad& bad) {
    const double x = t_s * rate_hz;
    const double n = std::round(x);
    if (!(t_s >= 0) || n > kMaxTicks) bad("expected a time >= 0 s and at most 2^53 ticks, got " + in_quotes(row));
    if (std::abs(x - n) > kWholeTickTolerance * std::max(1.0, n))
      bad("expected a time that is a whole number of ticks at simulation.rate_hz, got " + in_quotes(row));
    if (!(n > last_ticks)) bad("expected times increasing from row to row, got " + in_quotes(row));
    return n;
  }

  // ... and each field of a row as a number (blanks around it allowed); false
  // when it is not one. Finiteness is the caller's check.
  static bool parse_number(std::string_view x, double& out) {
    while (!x.empty() && x.back() == ' ') x.remove_suffix(1);
    while (!x.empty() && x.front() == ' ') x.remove_prefix(1);
    const auto [ptr, ec] = std::from_chars(x.data(), x.data() + x.size(), out);
    return !x.empty() && ec == std::errc{} && ptr == x.data() + x.size();
  }

  // The file `key` names, each data row handed to `take(row, bad)`, where
  // `bad(problem)` fails at the key naming file:line. Returns the file's path.
  template <typename Take>
  std::string for_each_table_row(const std::string& key, const std::string& named, const Take& take) const {
    const RawValue& v = *find(key);
    const NamedFile f = read_named_file(key, v, named);
    LineCursor lines(f.text);
    for (std::string_view row; next_table_row(lines, row);) {
      const std::size_t line = lines.line();
      const auto bad = [&](const std::string& problem) {
        fail_at(key, v, f.path + ":" + std::to_string(line) + ": " + problem);
      };
      take(row, bad);
    }
    return f.path;
  }

  // controller.reference.table_file: `t_s,angle_deg` lines (a header line
  // of those names, blank lines and # comments allowed), relative to the file
  // that names it (to the working directory from --set). Read whenever the
  // key is given, so a wrong name is an error under any reference type.
  void read_table(Scenario& s) const {
    const std::string key = "controller.reference.table_file";
    auto table = std::make_shared<ReferenceTable<double>>();
    constexpr double kMaxSegmentTicks = 16777216.0;  // 2^24: a segment's tick count stays exact in float
    double last_ticks = -1.0;
    const std::string file = for_each_table_row(key, s.reference_table_file, [&](std::string_view row, const auto& bad) {
      if (table->count == 0 && last_ticks < 0 && row == "t_s,angle_deg") return;
      const std::size_t comma = row.find(',');
      double t = 0, deg = 0;
      if (comma == std::string_view::npos || !parse_number(row.substr(0, comma), t) || !std::isfinite(t) ||
          !parse_number(row.substr(comma + 1), deg) || !std::isfinite(deg))
        bad("expected t_s,angle_deg (two finite numbers), got " + in_quotes(row));
      if (table->count == ReferenceTable<double>::kCapacity)
        bad("more than " + std::to_string(ReferenceTable<double>::kCapacity) + " points");
      const double n = row_tick(t, s.rate_hz, last_ticks, row, bad);
      if (last_ticks >= 0 && n - last_ticks > kMaxSegmentTicks)
        bad("expected at most 2^24 ticks between two points, got " + in_quotes(row));
      const double theta_min_deg = s.loop.controller.safety.theta_min_rad / kRadPerDeg;
      const double theta_max_deg = s.loop.controller.safety.theta_max_rad / kRadPerDeg;
      if (!(deg * kRadPerDeg >= s.loop.controller.safety.theta_min_rad &&
            deg * kRadPerDeg <= s.loop.controller.safety.theta_max_rad))
        bad("expected an angle inside the range of motion [" + number_text(theta_min_deg) + ", " +
            number_text(theta_max_deg) + "] deg (controller.safety.theta_min_deg, theta_max_deg), got " + in_quotes(row));
      table->tick[table->count] = static_cast<std::uint64_t>(n);
      table->angle_rad[table->count] = deg * kRadPerDeg;
      ++table->count;
      last_ticks = n;
    });
    if (table->count == 0) fail_at(key, *find(key), file + ": no points; expected t_s,angle_deg lines");
    s.reference_table = table;
    s.loop.controller.reference.table = s.reference_table.get();
  }

  // A reference outside the range of motion holds the knee in the range cut
  // for good (issue 20), so it is refused, named by the key that sets it
  // (ControllerConfig::reference_in_range() is the core's backstop; tables
  // are checked point by point in read_table()).
  void check_reference_in_range(const ControllerConfig<double>& c) const {
    const double lo = c.safety.theta_min_rad, hi = c.safety.theta_max_rad;
    const auto inside = [lo, hi](double x) { return x >= lo && x <= hi; };
    const std::string range = "inside the range of motion, controller.safety.theta_min_deg to theta_max_deg";
    switch (c.reference.type) {
      case ReferenceType::ramp_hold:
      case ReferenceType::ramp:
        require_range(inside(0.0), "controller.safety.theta_min_deg",
                      "a range of motion that holds the reference's start at 0 deg (theta_min_deg <= 0 <= theta_max_deg)");
        require_range(inside(c.reference.target_rad), "controller.reference.target_deg", "a target " + range);
        break;
      case ReferenceType::sine: {
        const double a = std::abs(c.reference.amplitude_rad);
        require_range(inside(c.reference.offset_rad - a) && inside(c.reference.offset_rad + a),
                      "controller.reference.amplitude_deg", "offset_deg +- amplitude_deg " + range);
        break;
      }
      case ReferenceType::table: break;
    }
  }

  // controller.open_loop.table_file (issue 21): a header line
  // `t_s,current_mA,tau_motor_Nm`, then one row per step of the protocol
  // (blank lines and # comments allowed, e.g. what a segment is for). Rows
  // hold until the next; every value must already lie within the safety
  // caps, so the supervisor never has to cut a designed protocol.
  void read_open_loop_table(Scenario& s) const {
    const std::string key = "controller.open_loop.table_file";
    const SafetyConfig<double>& caps = s.loop.controller.safety;
    auto table = std::make_shared<OpenLoopTable<double>>();
    constexpr std::string_view kHeader = "t_s,current_mA,tau_motor_Nm";
    bool header = false;
    double last_ticks = -1.0;
    const std::string file = for_each_table_row(key, s.open_loop_table_file, [&](std::string_view row, const auto& bad) {
      if (!header) {
        if (row != kHeader) bad("expected the header " + in_quotes(kHeader) + ", got " + in_quotes(row));
        header = true;
        return;
      }
      double field[3] = {};
      std::size_t n_fields = 0;
      for (std::string_view rest = row;;) {
        const std::size_t comma = rest.find(',');
        if (n_fields == 3) bad("expected 3 columns t_s,current_mA,tau_motor_Nm, got more in " + in_quotes(row));
        double out = 0;
        if (!parse_number(rest.substr(0, comma), out))
          bad("expected a number in column " + std::to_string(n_fields + 1) + ", got " + in_quotes(row));
        if (!std::isfinite(out)) bad("expected finite numbers, got " + in_quotes(row));
        field[n_fields++] = out;
        if (comma == std::string_view::npos) break;
        rest.remove_prefix(comma + 1);
      }
      if (n_fields != 3) bad("expected 3 columns t_s,current_mA,tau_motor_Nm, got " + in_quotes(row));
      if (table->count == OpenLoopTable<double>::kCapacity)
        bad("more than " + std::to_string(OpenLoopTable<double>::kCapacity) + " rows");
      const double n = row_tick(field[0], s.rate_hz, last_ticks, row, bad);
      if (!(field[1] >= 0 && field[1] <= caps.max_current_mA))
        bad("expected a current in [0, controller.safety.max_current_mA = " + shortest_text(caps.max_current_mA) +
            "] mA, got " + in_quotes(row));
      if (!(std::abs(field[2]) <= caps.max_torque_Nm))
        bad("expected a torque within +-controller.safety.max_torque_Nm = " + shortest_text(caps.max_torque_Nm) +
            " N m, got " + in_quotes(row));
      table->tick[table->count] = static_cast<std::uint64_t>(n);
      table->current_mA[table->count] = field[1];
      table->motor_torque_Nm[table->count] = field[2];
      ++table->count;
      last_ticks = n;
    });
    if (table->count == 0) fail_at(key, *find(key), file + ": no rows; expected " + std::string(kHeader) + " lines");
    s.open_loop_table = table;
    s.loop.open_loop_table = s.open_loop_table.get();
  }

  // A core validate() result, its field named relative to `section`.
  void check(const ParamError& e, const std::string& section) const {
    if (e.ok()) return;
    std::string path = section + "." + (e.section != nullptr ? std::string(e.section) + "." : "") + e.field;
    // The core holds radians where the key holds degrees (theta_min_rad <-
    // theta_min_deg), and ticks where it holds seconds (period_ticks <- period_s).
    if (!schema_.leaf(path)) {
      for (const auto& [rad, deg] : {std::pair{"_rad_s", "_deg_s"}, std::pair{"_rad", "_deg"}, std::pair{"_ticks", "_s"}}) {
        const std::size_t at = path.rfind(rad);
        if (at != std::string::npos && at + std::string_view(rad).size() == path.size()) {
          path = path.substr(0, at) + deg;
          break;
        }
      }
    }
    const RawValue* v = find(path);
    const std::string problem = std::string("expected ") + e.expected;
    if (v == nullptr) fail(path, 0, problem);
    fail_at(path, *v, problem + ", got " + in_quotes(v->text));
  }

  void require_range(bool ok, const std::string& path, const std::string& expected) const {
    if (ok) return;
    const RawValue* v = find(path);
    if (v == nullptr) fail(path, 0, "expected " + expected);
    fail_at(path, *v, "expected " + expected + ", got " + in_quotes(v->text));
  }

  // seconds at rate_hz as a whole number of ticks.
  [[nodiscard]] std::uint64_t ticks(const std::string& path, double seconds, double rate_hz) const {
    const double x = seconds * rate_hz;
    const double n = std::round(x);
    const bool whole = std::abs(x - n) <= kWholeTickTolerance * std::max(1.0, n);
    require_range(std::isfinite(x) && n <= kMaxTicks, path, "at most 2^53 ticks at simulation.rate_hz");
    std::string rate = find("simulation.rate_hz") ? find("simulation.rate_hz")->text : "the rate";
    require_range(whole, path, "a whole number of ticks at simulation.rate_hz = " + shown(rate) + " Hz");
    return static_cast<std::uint64_t>(n);
  }

};

// ---- build ---------------------------------------------------------------------------------
Scenario Loader::build() {
  Scenario s;
  s.source = source_;
  std::map<std::string_view, schema::Value> done;
  for (const Key& k : schema_.keys()) {
    const schema::Value v = read(k, s, done);
    k.store(s, v);
    done[k.path] = v;
  }

  // Derived fields (spec §6): the controller runs at the simulation's rate and
  // its fatigue observer with the plant's RK4 substeps (spec §4 step 6).
  ControllerConfig<double>& c = s.loop.controller;
  c.rate_hz = s.rate_hz;
  c.observer_substeps = s.loop.substeps;
  s.loop.patient_stimulator = s.plant_stimulator;  // the current drives the patient (issue 21)
  c.estimator.enabled = s.loop.fatigue_source == FatigueSource::estimator;  // as ClosedLoop does (controller_for)
  s.loop.duration_ticks = ticks("simulation.duration_s", s.duration_s, s.rate_hz);
  c.scheduler.dwell_ticks = ticks("controller.scheduler.dwell_s", s.scheduler_dwell_s, s.rate_hz);
  c.scheduler.period_ticks = ticks("controller.scheduler.period_s", s.scheduler_period_s, s.rate_hz);
  s.loop.initial_state =
      make_plant_state(s.initial.theta_rad, s.initial.omega_rad_s, s.initial.activation, s.initial.fatigue);
  const auto fault_tick = [&](const char* path, const std::optional<double>& seconds) -> std::optional<std::uint64_t> {
    if (!seconds) return std::nullopt;
    return ticks(path, *seconds, s.rate_hz);
  };
  FaultConfig& f = s.faults;
  f.stuck_from_tick = fault_tick("faults.sensor.stuck_from_s", s.fault_s.stuck_from_s);
  f.frozen_from_tick = fault_tick("faults.sensor.frozen_from_s", s.fault_s.frozen_from_s);
  f.dropout_from_tick = fault_tick("faults.sensor.dropout_from_s", s.fault_s.dropout_from_s);
  f.dropout_ticks = ticks("faults.sensor.dropout_s", s.fault_s.dropout_s, s.rate_hz);
  f.spike_tick = fault_tick("faults.sensor.spike_at_s", s.fault_s.spike_at_s);
  f.missed_from_tick = fault_tick("faults.timing.missed_from_s", s.fault_s.missed_from_s);
  f.fes_delay_ticks = ticks("faults.actuator.fes_delay_s", s.fault_s.fes_delay_s, s.rate_hz);
  require_range(f.fes_delay_ticks <= FaultConfig::kMaxDelayTicks, "faults.actuator.fes_delay_s",
                "at most " + std::to_string(FaultConfig::kMaxDelayTicks) + " ticks");
  f.disturbance_from_tick = ticks("faults.disturbance.from_s", s.fault_s.disturbance_from_s, s.rate_hz);
  f.clear_fault_tick = fault_tick("faults.clear_fault_at_s", s.fault_s.clear_fault_at_s);
  f.electrode_error_tick = fault_tick("faults.stimulator.electrode_error_at_s", s.fault_s.electrode_error_at_s);
  f.link_lost_tick = fault_tick("faults.stimulator.link_lost_at_s", s.fault_s.link_lost_at_s);

  if (!s.reference_table_file.empty()) read_table(s);
  if (!s.open_loop_table_file.empty()) read_open_loop_table(s);

  // Rules of the core's aggregates, each named by its key path.
  const PlantParams<double>& plant = s.loop.plant;
  check(plant.shank.validate(), "plant.shank");
  check(plant.passive.validate(), "plant.passive");
  check(plant.muscle.validate(), "plant.muscle");  // the dynamics' fields sit in plant.muscle too
  check(s.plant_stimulator.validate(), "plant.stimulator");
  check(c.model.shank.validate(), "controller.model.shank");
  check(c.model.passive.validate(), "controller.model.passive");
  check(c.model.muscle.validate(), "controller.model.muscle");
  check(c.stimulator.validate(), "controller.model.stimulator");
  check(c.estimator.validate(), "controller.estimator");
  check(c.reference.validate(), "controller.reference");
  check(c.motor_pid.validate(), "controller.motor_pid");
  check(c.fes_pid.validate(), "controller.fes_pid");
  check(c.scheduler.validate(), "controller.scheduler");
  check(c.observer.validate(), "controller.fatigue_observer");
  check(c.safety.validate(), "controller.safety");
  check(c.stimulation.validate_safety(), "controller.safety");
  check(c.stimulation.validate(c.safety.max_current_mA), "stimulation");
  require_range(c.safety.max_current_mA >= c.stimulator.threshold_current_mA, "controller.safety.max_current_mA",
                "a current >= plant.stimulator.threshold_current_mA");
  check_reference_in_range(c);
  // The core bounds the fault damping with the controller's model J; the
  // simulated patient's J is known here too, and the smaller one decides.
  const double damping_inertia_kgm2 =
      std::min({plant.shank.inertia_kgm2, c.model.shank.inertia_kgm2, kMaxDampingInertia_kgm2});
  require_range(c.safety.fault_damping_Nm_s_rad <= kMaxFaultDampingPerInertiaRate * damping_inertia_kgm2 * c.rate_hz,
                "controller.safety.fault_damping_Nm_s_rad",
                "at most 0.343 x rate_hz x the smaller of plant.shank.inertia_kgm2 and controller.model.shank.inertia_kgm2 "
                "(capped at 2 kg m^2; docs/safety.md)");
  // The core's own precondition of HybridController, kept as a backstop.
  if (const ParamError e = c.validate(); !e.ok()) {
    // The controller-level rules, named by the key that sets them: the
    // member path (section.field) under controller, but the rate and the
    // observer's substeps are simulation keys, and the observer's section is
    // fatigue_observer.
    const std::string field = e.field;
    const std::string section = e.section != nullptr ? e.section : "";
    if (field == "rate_hz" || field == "substeps") {
      check({e.field, e.expected}, "simulation");
    } else if (section == "observer") {
      check({e.field, e.expected}, "controller.fatigue_observer");
    } else {
      check(e, "controller");
    }
  }
  s.warnings = warnings_;
  return s;
}

std::string read_file(const std::string& path, const LoaderLimits& limits) {
  TextFile file = read_text_file(path, limits.max_file_bytes, "YAML file", "config file");
  if (!file.problem.empty()) throw ConfigError(path, "", 0, file.problem);
  return std::move(file.text);
}

// The document of `loader`'s file, then the files its `extends:` chain names,
// nearest first. A cycle or a chain longer than kMaxExtendsChain is an error
// at the `extends:` line that closes or overruns it; every error from a file
// up the chain names the chain.
void read_chain(Loader& loader, const std::string& text, std::span<const Key> keys, std::span<const KeyAlias> aliases) {
  namespace fs = std::filesystem;
  loader.read_document(text);
  std::vector<std::string> chain{loader.source()};
  const auto chain_text = [&chain] {
    std::string out;
    for (const std::string& f : chain) out += (out.empty() ? "" : " extends ") + f;
    return out;
  };
  std::optional<Loader::Extends> next = loader.extends();
  while (next) {
    const std::string from = chain.back();  // a copy: chain grows below
    const std::string file = (fs::path(from).parent_path() / next->path).lexically_normal().string();
    const auto fail = [&](const std::string& problem) {
      throw ConfigError(from, kExtendsKey, next->line, problem);
    };
    const bool cycle = std::any_of(chain.begin(), chain.end(), [&file](const std::string& earlier) {
      std::error_code ec;
      return earlier == file || fs::equivalent(earlier, file, ec);
    });
    if (cycle) {
      chain.push_back(file);
      fail("makes a cycle: " + chain_text());
    }
    if (chain.size() >= kMaxExtendsChain) {
      chain.push_back(file);
      fail("a chain of more than " + std::to_string(kMaxExtendsChain) + " files: " + chain_text());
    }
    Loader layer(file, loader.limits(), keys, aliases);
    std::string layer_text;
    try {
      layer_text = read_file(file, loader.limits());
    } catch (const ConfigError& e) {
      fail(in_quotes(next->path) + (file == next->path ? "" : " (" + file + ")") + ": " + e.problem());
    }
    chain.push_back(file);
    try {
      layer.read_document(layer_text);
    } catch (const ConfigError& e) {
      throw ConfigError(e.file(), e.key_path(), e.line(), e.problem() + " (" + chain_text() + ")");
    }
    loader.adopt(layer, chain_text());
    next = layer.extends();
  }
}

}  // namespace

ConfigError::ConfigError(std::string file, std::string key_path, std::size_t line, std::string problem,
                         bool from_override)
    : std::runtime_error(format_line(file, key_path, line, problem, from_override)),
      file_(std::move(file)),
      key_path_(std::move(key_path)),
      line_(line),
      problem_(std::move(problem)) {}

std::optional<Override> parse_override(std::string_view argument) {
  const std::size_t eq = argument.find('=');
  if (eq == std::string_view::npos || eq == 0) return std::nullopt;
  const std::string_view key = argument.substr(0, eq);
  for (const char ch : key) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                    ch == '_' || ch == '.';
    if (!ok) return std::nullopt;
  }
  if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string_view::npos) return std::nullopt;
  return Override{std::string(key), std::string(argument.substr(eq + 1))};
}

Scenario schema::load_with_schema(const std::string& text, const std::string& source_name,
                                  const std::vector<Override>& overrides, std::span<const Key> keys,
                                  std::span<const KeyAlias> aliases, const LoaderLimits& limits) {
  if (text.size() > limits.max_file_bytes)
    throw ConfigError(source_name, "", 0,
                      "is larger than the " + std::to_string(limits.max_file_bytes) + "-byte limit for a config file");
  Loader loader(source_name, limits, keys, aliases);
  read_chain(loader, text, keys, aliases);
  for (const Override& o : overrides) loader.apply(o);
  return loader.build();
}

Scenario load_scenario_text(const std::string& text, const std::string& source_name,
                            const std::vector<Override>& overrides, const LoaderLimits& limits) {
  return schema::load_with_schema(text, source_name, overrides, schema::config_schema(), schema::config_key_aliases(),
                                  limits);
}

Scenario load_scenario(const std::string& path, const std::vector<Override>& overrides, const LoaderLimits& limits) {
  return load_scenario_text(read_file(path, limits), path, overrides, limits);
}

std::string printable_text(std::string_view text) { return shown(text); }

}  // namespace kneectl
