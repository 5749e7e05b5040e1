// knee_sim end to end: the real binary on real files. Bad input must give the
// documented exit code, one line on stderr naming the file and the key path
// (or the file problem), and nothing on stdout.
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "app_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace kneectl::test;  // app_test_support.hpp and process.hpp

const std::string kKneeSim = KNEE_SIM_PATH;
const fs::path kData = CLI_TEST_DATA_DIR;

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kCanLimitMemory = false;  // ASan reserves terabytes of address space
#else
constexpr bool kCanLimitMemory = true;
#endif
// Address-space cap for hostile inputs: a clean error must not need more.
constexpr int kHostileMemoryKiB = 512 * 1024;
// Wall-time bound for a rejected input (it is rejected while parsing).
constexpr double kHostileMaxWallS = 5.0;
// Every run is killed after this long, so a hang fails its test (timed_out)
// instead of hanging the suite. Far above any run's real time: not a timing check.
constexpr double kKillAfterS = 120.0;

ProcessResult knee_sim(const std::vector<std::string>& args, int memory_kib = 0) {
  std::vector<std::string> argv;
  if (memory_kib > 0 && kCanLimitMemory) {
    argv = {"/bin/sh", "-c", "ulimit -v " + std::to_string(memory_kib) + " && exec \"$0\" \"$@\"", kKneeSim};
  } else {
    argv = {kKneeSim};
  }
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv, kKillAfterS);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path write_work_file(const std::string& name, const std::string& text) {
  fs::create_directories(kWork);
  const fs::path p = kWork / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// ---- line-based edits of paper.yaml (2-space indentation) --------------------------
struct YamlLines {
  std::vector<std::string> lines;

  explicit YamlLines(const std::string& text) {
    std::stringstream ss(text);
    for (std::string l; std::getline(ss, l);) lines.push_back(l);
  }
  [[nodiscard]] std::string text() const {
    std::string out;
    for (const std::string& l : lines) out += l + "\n";
    return out;
  }
  static std::size_t indent(const std::string& l) { return l.find_first_not_of(' '); }

  // Index of the line holding the dotted key path; throws if absent.
  [[nodiscard]] std::size_t find(const std::string& path) const {
    std::size_t from = 0;
    std::size_t depth = 0;
    std::size_t found = 0;
    std::stringstream ss(path);
    for (std::string part; std::getline(ss, part, '.'); ++depth) {
      bool hit = false;
      for (std::size_t i = from; i < lines.size(); ++i) {
        if (indent(lines[i]) == 2 * depth && lines[i].compare(2 * depth, part.size() + 1, part + ":") == 0) {
          found = i;
          from = i + 1;
          hit = true;
          break;
        }
      }
      if (!hit) throw std::runtime_error("no key " + path + " in paper.yaml");
    }
    return found;
  }
  // End (exclusive) of the block starting at line i.
  [[nodiscard]] std::size_t block_end(std::size_t i) const {
    std::size_t j = i + 1;
    while (j < lines.size() && (lines[j].empty() || indent(lines[j]) > indent(lines[i]))) ++j;
    return j;
  }
  // Each returns the 1-based line the change is on.
  std::size_t set(const std::string& path, const std::string& value) {
    const std::size_t i = find(path);
    const std::size_t end = block_end(i);
    const std::string key = lines[i].substr(0, lines[i].find(':'));
    lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(i) + 1, lines.begin() + static_cast<std::ptrdiff_t>(end));
    lines[i] = key + ": " + value;
    return i + 1;
  }
  void remove(const std::string& path) {
    const std::size_t i = find(path);
    lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(i), lines.begin() + static_cast<std::ptrdiff_t>(block_end(i)));
  }
  std::size_t insert_after(const std::string& path, const std::string& line_text) {
    const std::size_t i = find(path);
    lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(i) + 1,
                 std::string(indent(lines[i]), ' ') + line_text);
    return i + 2;
  }
  std::size_t append(const std::string& line_text) {
    lines.push_back(line_text);
    return lines.size();
  }
};

YamlLines paper_lines() { return YamlLines(read_text(kPaper)); }

// ---- the bad-input table ---------------------------------------------------------------
struct Prepared {
  std::vector<std::string> args;
  std::string file;       // must be named in the message ("" = none)
  std::size_t line = 0;   // must be named as file:line when > 0
};

struct BadCase {
  std::string name;
  std::function<Prepared(const std::string& name)> prepare;
  int exit_code;
  std::vector<std::string> must_contain;
  bool hostile = false;  // also bound time and memory
};

// paper.yaml with one edit, written to <name>.yaml.
Prepared edited(const std::string& name, const std::function<std::size_t(YamlLines&)>& edit) {
  YamlLines y = paper_lines();
  const std::size_t line = edit(y);
  const std::string path = write_work_file(name + ".yaml", y.text()).string();
  return {{"--config", path}, path, line};
}

std::function<Prepared(const std::string&)> set_value(const std::string& key, const std::string& value) {
  return [key, value](const std::string& name) {
    return edited(name, [&](YamlLines& y) { return y.set(key, value); });
  };
}
std::function<Prepared(const std::string&)> remove_key(const std::string& key) {
  return [key](const std::string& name) {
    return edited(name, [&](YamlLines& y) {
      y.remove(key);
      return std::size_t{0};
    });
  };
}
std::function<Prepared(const std::string&)> raw_file(const std::string& text, std::size_t line = 0) {
  return [text, line](const std::string& name) {
    const std::string path = write_work_file(name + ".yaml", text).string();
    return Prepared{{"--config", path}, path, line};
  };
}
// paper.yaml plus options; `names_file`: a config error names the file, a
// usage error (the command line itself) need not.
std::function<Prepared(const std::string&)> paper_args(std::vector<std::string> extra, bool names_file = true) {
  return [extra, names_file](const std::string&) {
    Prepared p{{"--config", kPaper}, names_file ? kPaper : std::string(), 0};
    p.args.insert(p.args.end(), extra.begin(), extra.end());
    return p;
  };
}
std::function<Prepared(const std::string&)> data_file(const std::string& file) {
  return [file](const std::string&) {
    const std::string path = (kData / file).string();
    return Prepared{{"--config", path}, path, 0};
  };
}

std::string repeat(const std::string& s, std::size_t n) {
  std::string out;
  out.reserve(s.size() * n);
  for (std::size_t i = 0; i < n; ++i) out += s;
  return out;
}

constexpr int kUsage = 2;
constexpr int kConfig = 3;

std::vector<BadCase> bad_cases() {
  std::vector<BadCase> c;
  // missing keys
  c.push_back({"missing_mass", remove_key("plant.shank.mass_kg"), kConfig, {"plant.shank.mass_kg", "missing"}});
  c.push_back({"missing_fes_kd", remove_key("controller.fes_pid.kd"), kConfig, {"controller.fes_pid.kd", "missing"}});
  c.push_back({"missing_scheduler", remove_key("controller.scheduler"), kConfig,
               {"controller.scheduler.type", "missing"}});
  c.push_back({"missing_rate", remove_key("simulation.rate_hz"), kConfig, {"simulation.rate_hz", "missing"}});
  c.push_back({"missing_mu_min", remove_key("plant.muscle.mu_min"), kConfig, {"plant.muscle.mu_min", "missing"}});
  c.push_back({"missing_sine_keys",
               [](const std::string& n) {
                 Prepared p = set_value("controller.reference.type", "sine")(n);
                 p.line = 0;  // a missing key has no line
                 return p;
               },
               kConfig, {"controller.reference.offset_deg", "missing"}});
  // unknown keys
  c.push_back({"unknown_key_typo",
               [](const std::string& n) {
                 return edited(n, [](YamlLines& y) { return y.insert_after("plant.shank.mass_kg", "mas_kg: 4.23"); });
               },
               kConfig, {"plant.shank.mas_kg", "unknown key", "did you mean plant.shank.mass_kg"}});
  c.push_back({"unknown_top_level",
               [](const std::string& n) { return edited(n, [](YamlLines& y) { return y.append("plotting: true"); }); },
               kConfig, {"plotting", "unknown key", "plant"}});
  c.push_back({"unknown_misplaced_key",
               [](const std::string& n) {
                 return edited(n, [](YamlLines& y) { return y.insert_after("controller.transfer", "dwell_s: 10"); });
               },
               kConfig, {"controller.dwell_s", "did you mean controller.scheduler.dwell_s"}});
  // wrong types
  c.push_back({"kp_not_a_number", set_value("controller.fes_pid.kp", "abc"), kConfig,
               {"controller.fes_pid.kp", "expected a finite number, got \"abc\""}});
  c.push_back({"kp_quoted_number", set_value("controller.fes_pid.kp", "\"1.87\""), kConfig,
               {"controller.fes_pid.kp", "quoted"}});
  c.push_back({"kp_empty", set_value("controller.motor_pid.kp", ""), kConfig,
               {"controller.motor_pid.kp", "no value"}});
  c.push_back({"leaf_is_mapping", set_value("controller.motor_pid.kd", "{a: 1}"), kConfig,
               {"controller.motor_pid.kd", "mapping"}});
  c.push_back({"leaf_is_sequence", set_value("plant.passive.d1", "[1, 2]"), kConfig, {"plant.passive.d1", "sequence"}});
  c.push_back({"section_is_scalar", set_value("plant.passive", "3"), kConfig, {"plant.passive", "expected a mapping"}});
  c.push_back({"number_out_of_range", set_value("plant.muscle.c0", "1e400"), kConfig, {"plant.muscle.c0", "1e400"}});
  c.push_back({"substeps_fraction", [](const std::string& n) {
                 return edited(n, [](YamlLines& y) { return y.set("simulation.substeps", "2.5"); });
               }, kConfig, {"simulation.substeps", "whole number"}});
  // non-finite
  c.push_back({"nan_yaml", set_value("plant.shank.mass_kg", ".nan"), kConfig, {"plant.shank.mass_kg", "finite"}});
  c.push_back({"nan_plain", set_value("plant.passive.d2", "nan"), kConfig, {"plant.passive.d2", "finite"}});
  c.push_back({"inf_yaml", set_value("plant.shank.inertia_kgm2", ".inf"), kConfig, {"plant.shank.inertia_kgm2", "finite"}});
  c.push_back({"minus_inf", set_value("controller.fes_pid.ki", "-.inf"), kConfig, {"controller.fes_pid.ki", "finite"}});
  // ranges
  c.push_back({"zero_activation_tau", set_value("plant.muscle.activation_tau_s", "0"), kConfig,
               {"plant.muscle.activation_tau_s", "> 0"}});
  c.push_back({"negative_fatigue_tau", set_value("plant.muscle.fatigue_tau_s", "-29.17"), kConfig,
               {"plant.muscle.fatigue_tau_s", "> 0"}});
  c.push_back({"zero_recovery_tau", set_value("plant.muscle.recovery_tau_s", "0"), kConfig,
               {"plant.muscle.recovery_tau_s", "> 0"}});
  c.push_back({"zero_mass", set_value("plant.shank.mass_kg", "0"), kConfig, {"plant.shank.mass_kg", "> 0"}});
  c.push_back({"negative_inertia", set_value("plant.shank.inertia_kgm2", "-0.769"), kConfig,
               {"plant.shank.inertia_kgm2", "> 0"}});
  c.push_back({"zero_rate", set_value("simulation.rate_hz", "0"), kConfig, {"simulation.rate_hz", "[20, 10000]"}});
  c.push_back({"zero_duration", set_value("simulation.duration_s", "0"), kConfig, {"simulation.duration_s", "> 0"}});
  c.push_back({"duration_not_whole_ticks", set_value("simulation.duration_s", "100.001"), kConfig,
               {"simulation.duration_s", "whole number of ticks"}});
  c.push_back({"dwell_not_whole_ticks", set_value("controller.scheduler.dwell_s", "10.005"), kConfig,
               {"controller.scheduler.dwell_s", "whole number of ticks"}});
  c.push_back({"period_not_whole_ticks", set_value("controller.scheduler.period_s", "19.999"), kConfig,
               {"controller.scheduler.period_s", "whole number of ticks"}});
  c.push_back({"period_zero", set_value("controller.scheduler.period_s", "0"), kConfig,
               {"controller.scheduler.period_s", "> 0"}});
  c.push_back({"dwell_negative", set_value("controller.scheduler.dwell_s", "-10"), kConfig,
               {"controller.scheduler.dwell_s", ">= 0"}});
  c.push_back({"saturation_equals_threshold", set_value("plant.stimulator.saturation_current_mA", "18.1"), kConfig,
               {"plant.stimulator.saturation_current_mA", "threshold_current_mA"}});
  c.push_back({"saturation_below_threshold", set_value("plant.stimulator.saturation_current_mA", "10"), kConfig,
               {"plant.stimulator.saturation_current_mA"}});
  c.push_back({"threshold_current_negative", set_value("plant.stimulator.threshold_current_mA", "-1"), kConfig,
               {"plant.stimulator.threshold_current_mA", ">= 0"}});
  c.push_back({"mu_min_zero", set_value("plant.muscle.mu_min", "0"), kConfig, {"plant.muscle.mu_min", "(0, 1)"}});
  c.push_back({"mu_min_one", set_value("plant.muscle.mu_min", "1"), kConfig, {"plant.muscle.mu_min", "(0, 1)"}});
  c.push_back({"fatigue_threshold_above_one", set_value("controller.scheduler.fatigue_threshold", "1.5"), kConfig,
               {"controller.scheduler.fatigue_threshold", "[0, 1]"}});
  c.push_back({"fatigue_threshold_negative", set_value("controller.scheduler.fatigue_threshold", "-0.1"), kConfig,
               {"controller.scheduler.fatigue_threshold", "[0, 1]"}});
  c.push_back({"substeps_zero", set_value("simulation.substeps", "0"), kConfig, {"simulation.substeps", "[1,"}});
  c.push_back({"cvode_rtol_zero", set_value("simulation.cvode.rtol", "0"), kConfig, {"simulation.cvode.rtol", "> 0"}});
  c.push_back({"initial_fatigue_above_one", set_value("initial_state.fatigue", "1.5"), kConfig,
               {"initial_state.fatigue", "[0, 1]"}});
  c.push_back({"observer_mu_min_out_of_range",
               [](const std::string& n) {
                 return edited(n, [](YamlLines& y) {
                   y.append("  fatigue_observer:");
                   return y.append("    mu_min: 2");
                 });
               },
               kConfig, {"controller.fatigue_observer.mu_min", "(0, 1)"}});
  c.push_back({"ramp_s_negative", set_value("controller.reference.ramp_s", "-5"), kConfig,
               {"controller.reference.ramp_s", ">= 0"}});
  // choices
  c.push_back({"scheduler_type_typo", set_value("controller.scheduler.type", "pdtt"), kConfig,
               {"controller.scheduler.type", "pdt, fes_only, motor_only", "did you mean pdt"}});
  c.push_back({"integrator_unknown", set_value("simulation.integrator", "euler"), kConfig,
               {"simulation.integrator", "rk4, cvode"}});
  c.push_back({"transfer_unknown", set_value("controller.transfer", "bumpless"), kConfig,
               {"controller.transfer", "hold, reset"}});
  c.push_back({"duplicate_key",
               [](const std::string& n) {
                 return edited(n, [](YamlLines& y) { return y.insert_after("controller.fes_pid.kp", "kp: 2.0"); });
               },
               kConfig, {"controller.fes_pid.kp", "duplicate key"}});
  // whole-file problems
  c.push_back({"empty_file", raw_file(""), kConfig, {"empty"}});
  c.push_back({"comments_only", raw_file("# nothing here\n\n# at all\n"), kConfig, {"empty"}});
  c.push_back({"not_yaml", raw_file("plant: {shank: {mass_kg: 1}\n", 2), kConfig, {"not valid YAML"}});
  c.push_back({"sequence_before_syntax_error", raw_file("plant:\n  shank: [unclosed\n  passive: {\n", 2), kConfig,
               {"plant.shank", "got a sequence"}});
  c.push_back({"top_level_sequence", raw_file("- 1\n- 2\n", 1), kConfig, {"top level", "sequence"}});
  c.push_back({"top_level_scalar", raw_file("just some words\n", 1), kConfig, {"top level"}});
  c.push_back({"two_documents", raw_file(read_text(kPaper) + "---\nplant: {}\n"), kConfig, {"more than one YAML document"}});
  c.push_back({"two_documents_after_end_marker", raw_file(read_text(kPaper) + "...\nplant: {}\n"), kConfig,
               {"more than one YAML document"}});
  c.push_back({"invalid_utf8", raw_file("plant:\n  shank: \xff\xfe\n", 2), kConfig, {"UTF-8"}});
  // Deep nesting is an error at the first level the schema does not have.
  c.push_back({"deep_flow_nesting", raw_file("plant: " + repeat("[", 200000) + "\n", 1), kConfig,
               {"plant", "got a sequence"}, true});
  c.push_back({"deep_flow_map_nesting", raw_file("plant: {shank: {mass_kg: " + repeat("{a: ", 200000) + "\n", 1), kConfig,
               {"plant.shank.mass_kg", "expected a single value, got a mapping"}, true});
  c.push_back({"deep_block_nesting",
               [](const std::string& n) {
                 std::string text = "plant:\n  shank:\n    mass_kg:\n";
                 for (std::size_t d = 3; d < 400; ++d) text += std::string(2 * d, ' ') + "x:\n";
                 return raw_file(text, 4)(n);
               },
               kConfig, {"plant.shank.mass_kg", "expected a single value, got a mapping"}, true});
  c.push_back({"deep_sequence_nesting", raw_file("plant:\n  shank:\n    mass_kg:\n      " + repeat("- ", 300000) + "1\n"),
               kConfig, {"plant.shank.mass_kg", "expected a single value, got a sequence"}, true});
  // yaml-cpp 0.7 loops on a token no document consumes (LoadAll appends null
  // documents without end); its older scanner loops ("[:", "{:") must stay fixed.
  c.push_back({"lone_comma", raw_file(",", 1), kConfig, {"not valid YAML", "unexpected \",\""}, true});
  c.push_back({"comma_after_mapping", raw_file("  a: 1\n, ", 1), kConfig, {"a: unknown key"}, true});  // first problem first
  c.push_back({"comma_after_valid_document", raw_file("plant: {}\n...\n, ", 3), kConfig,
               {"not valid YAML", "unexpected \",\""}, true});
  c.push_back({"comma_after_paper", raw_file(read_text(kPaper) + ",\n"), kConfig, {"not valid YAML"}, true});
  c.push_back({"comma_after_anchor", raw_file("&a ,\n", 1), kConfig, {"not valid YAML", "unexpected \",\""}, true});
  c.push_back({"comma_lines", raw_file(repeat(",\n", 1000)), kConfig, {"not valid YAML"}, true});
  c.push_back({"flow_seq_colon", raw_file("[:"), kConfig, {"not valid YAML"}, true});
  c.push_back({"flow_map_colon", raw_file("{:"), kConfig, {"not valid YAML"}, true});
  c.push_back({"alias_bomb", data_file("alias_bomb.yaml"), kConfig, {"lol", "unknown key"}, true});
  c.push_back({"alias_bomb_in_schema", data_file("alias_bomb_in_schema.yaml"), kConfig,
               {"plant.shank", "expected a mapping"}, true});
  c.push_back({"alias_bomb_mapping", data_file("alias_bomb_mapping.yaml"), kConfig,
               {"controller.reference", "unknown key"}, true});
  c.push_back({"binary_data",
               [](const std::string& n) {
                 std::string bytes;
                 for (int i = 0; i < 4096; ++i) bytes += static_cast<char>((i * 37 + 11) & 0xff);
                 const std::string path = write_work_file(n + ".bin", bytes).string();
                 return Prepared{{"--config", path}, path, 0};
               },
               kConfig, {"not a YAML text file"}, true});
  c.push_back({"huge_file",
               [](const std::string& n) {
                 fs::create_directories(kWork);
                 const fs::path p = kWork / (n + ".yaml");
                 {
                   std::ofstream out(p, std::ios::binary);
                   const std::string block = repeat("# padding padding padding padding padding padding\n", 20000);
                   for (std::size_t written = 0; written < 100u * 1000u * 1000u; written += block.size()) out << block;
                 }
                 return Prepared{{"--config", p.string()}, p.string(), 0};
               },
               kConfig, {"limit"}, true});
  c.push_back({"missing_file", [](const std::string&) {
                 const std::string p = (kWork / "does_not_exist.yaml").string();
                 return Prepared{{"--config", p}, p, 0};
               }, kConfig, {"cannot open"}});
  c.push_back({"directory", [](const std::string&) {
                 fs::create_directories(kWork);
                 return Prepared{{"--config", kWork.string()}, kWork.string(), 0};
               }, kConfig, {"directory"}});
  // --set
  c.push_back({"set_unknown_key", paper_args({"--set", "controller.fes_pid.kq=1"}), kConfig,
               {"--set controller.fes_pid.kq", "unknown key"}});
  c.push_back({"set_unknown_section", paper_args({"--set", "nothing.here=1"}), kConfig,
               {"--set nothing.here", "unknown key"}});
  c.push_back({"set_bad_value", paper_args({"--set", "controller.fes_pid.kp=abc"}), kConfig,
               {"--set controller.fes_pid.kp", "\"abc\""}});
  c.push_back({"set_out_of_range", paper_args({"--set", "controller.scheduler.fatigue_threshold=2"}), kConfig,
               {"--set controller.scheduler.fatigue_threshold", "[0, 1]"}});
  c.push_back({"set_sequence_value", paper_args({"--set", "plant.passive.d1=[1,2]"}), kConfig,
               {"--set plant.passive.d1", "single value"}});
  c.push_back({"set_undefined_alias", paper_args({"--set", "controller.fes_pid.kp=*nowhere"}), kConfig,
               {"--set controller.fes_pid.kp", "not a YAML scalar"}});
  for (const auto& [name, value] : std::vector<std::pair<std::string, std::string>>{
           {"set_lone_comma", ","}, {"set_comma_after_tag", "&a !t ,"}, {"set_flow_seq_colon", "[:"}, {"set_flow_map_colon", "{:"}})
    c.push_back({name, paper_args({"--set", "controller.fes_pid.kp=" + value}), kConfig,
                 {"--set controller.fes_pid.kp", "not a YAML scalar"}, true});
  c.push_back({"set_comma_after_mapping", paper_args({"--set", "controller.fes_pid.kp=  a: 1\n, "}), kConfig,
               {"--set controller.fes_pid.kp", "expected a single value, got a mapping"}, true});
  c.push_back({"set_two_documents", paper_args({"--set", "controller.fes_pid.kp=1\n---\n2"}), kConfig,
               {"--set controller.fes_pid.kp", "more than one YAML document"}, true});
  c.push_back({"set_alias_bad_value", paper_args({"--set", "controller.robot_pid.kp=abc"}), kConfig,
               {"--set controller.robot_pid.kp", "expected a finite number"}});
  c.push_back({"alias_and_current_name", [](const std::string& n) {
                 return edited(n, [](YamlLines& y) { return y.append("  robot_pid: {kp: 1}"); });
               }, kConfig, {"controller.robot_pid", "duplicate key", "deprecated alias of motor_pid"}});
  c.push_back({"set_control_byte", paper_args({"--set", std::string("controller.fes_pid.kp=1\x01")}), kConfig,
               {"--set controller.fes_pid.kp", "control byte"}});
  c.push_back({"set_value_too_long", paper_args({"--set", "controller.fes_pid.kp=" + repeat("9", 100000)}), kConfig,
               {"--set controller.fes_pid.kp", "longer than"}, true});
  c.push_back({"set_section", paper_args({"--set", "plant.shank=1"}), kConfig, {"--set plant.shank", "section"}});
  c.push_back({"set_no_equals", paper_args({"--set", "controller.fes_pid.kp"}, false), kUsage, {"--set", "dotted.key=value"}});
  c.push_back({"set_empty_key", paper_args({"--set", "=3"}, false), kUsage, {"--set", "dotted.key=value"}});
  // command line
  c.push_back({"no_config", [](const std::string&) { return Prepared{{}, "", 0}; }, kUsage, {"--config"}});
  c.push_back({"unknown_option", paper_args({"--frobnicate"}, false), kUsage, {"--frobnicate"}});
  c.push_back({"integrator_option_bad", paper_args({"--integrator", "euler"}, false), kUsage, {"euler"}});
  c.push_back({"settle_negative", paper_args({"--settle-s", "-1"}, false), kUsage, {"--settle-s", "finite number of seconds >= 0"}});
  c.push_back({"settle_nan", paper_args({"--settle-s", "nan"}, false), kUsage, {"--settle-s", "finite number of seconds >= 0"}});
  c.push_back({"hysteresis_without_recovery", paper_args({"--set", "controller.scheduler.type=hysteresis"}), kConfig,
               {"controller.scheduler.recovery_threshold", "required when controller.scheduler.type is hysteresis"}});
  c.push_back({"hysteresis_recovery_not_above", paper_args({"--set", "controller.scheduler.type=hysteresis", "--set",
                                                           "controller.scheduler.recovery_threshold=0.95"}),
               kConfig, {"controller.scheduler.recovery_threshold", "(fatigue_threshold, 1]"}});
  c.push_back({"summary_json_unwritable", paper_args({"--summary-json", "/nonexistent-dir/summary.json"}, false), kUsage,
               {"--summary-json"}});
#if !defined(KNEECTL_HAVE_CVODE)
  c.push_back({"cvode_not_built", paper_args({"--integrator", "cvode"}), kUsage, {"cvode integrator not built"}});
#endif
  return c;
}

void PrintTo(const BadCase& bc, std::ostream* os) { *os << bc.name; }

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, CleanErrorNoOutput) {
  const BadCase& bc = GetParam();
  const Prepared p = bc.prepare(bc.name);
  const ProcessResult r = knee_sim(p.args, bc.hostile ? kHostileMemoryKiB : 0);
  ASSERT_FALSE(r.timed_out) << "knee_sim did not end; killed after " << kKillAfterS << " s";
  EXPECT_EQ(r.signal, 0) << r.err;
  EXPECT_EQ(r.exit_code, bc.exit_code) << r.err;
  EXPECT_TRUE(r.out.empty()) << "stdout: " << r.out.substr(0, 200);
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line expected: " << r.err;
  EXPECT_EQ(r.err.back(), '\n');
  EXPECT_LT(r.err.size(), 512u + p.file.size()) << r.err;
  if (!p.file.empty()) {
    const std::string where = p.line > 0 ? p.file + ":" + std::to_string(p.line) + ":" : p.file;
    EXPECT_NE(r.err.find(where), std::string::npos) << "expected \"" << where << "\" in: " << r.err;
  }
  for (const std::string& s : bc.must_contain) EXPECT_NE(r.err.find(s), std::string::npos) << s << " not in: " << r.err;
  if (bc.hostile) {
    EXPECT_LT(r.wall_s, kHostileMaxWallS);
  }
  if (bc.name == "huge_file") fs::remove(kWork / "huge_file.yaml");
}

INSTANTIATE_TEST_SUITE_P(KneeSim, BadInput, ::testing::ValuesIn(bad_cases()),
                         [](const ::testing::TestParamInfo<BadCase>& param_info) { return param_info.param.name; });

// ---- good runs ----------------------------------------------------------------------------
std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || s[i] == sep) {
      out.push_back(s.substr(start, i - start));
      start = i + 1;
    }
  }
  return out;
}

double to_double(const std::string& s) {
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || ptr != s.data() + s.size()) throw std::runtime_error("not a number: " + s);
  return v;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

Csv parse_csv(const std::string& text) {
  Csv csv;
  std::vector<std::string> lines = split(text, '\n');
  if (!lines.empty() && lines.back().empty()) lines.pop_back();
  csv.header = split(lines.at(0), ',');
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::vector<double> row;
    for (const std::string& f : split(lines[i], ',')) row.push_back(to_double(f));
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

const std::string kHeader =
    "t_s,ref_deg,theta_deg,error_deg,omega_deg_s,activation,fatigue,fatigue_estimate,u_fes,current_mA,"
    "tau_motor_Nm,tau_fes_Nm,tau_passive_Nm,tau_gravity_Nm,mode,stage,status,fault,fatigue_std,"
    "disturbance_estimate_Nm";

std::size_t column(const Csv& csv, const std::string& name) {
  const auto it = std::find(csv.header.begin(), csv.header.end(), name);
  if (it == csv.header.end()) throw std::runtime_error("no column " + name);
  return static_cast<std::size_t>(it - csv.header.begin());
}

const ProcessResult& paper_run() {
  static const ProcessResult r = knee_sim({"--config", kPaper});
  return r;
}

TEST(KneeSimCsv, PaperRunSucceedsWithSummaryOnStderr) {
  const ProcessResult& r = paper_run();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("RMS error"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("mode switches"), std::string::npos) << r.err;
}

TEST(KneeSimCsv, HeaderIsExactAndEveryTickHasOneRow) {
  const ProcessResult& r = paper_run();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')), kHeader);
  const Csv csv = parse_csv(r.out);
  ASSERT_EQ(csv.rows.size(), 10001u);  // ticks 0 … 10000 (spec §6, §8)
  for (const auto& row : csv.rows) ASSERT_EQ(row.size(), 20u);  // spec §7: 16 model columns, status, fault, fatigue_std, disturbance_estimate_Nm
}

TEST(KneeSimCsv, TimeIsTickOverRateExactly) {
  const Csv csv = parse_csv(paper_run().out);
  const std::size_t t = column(csv, "t_s");
  for (std::size_t k = 0; k < csv.rows.size(); ++k)
    ASSERT_EQ(csv.rows[k][t], static_cast<double>(k) / 100.0) << "row " << k;
}

TEST(KneeSimCsv, ColumnsAreConsistent) {
  const Csv csv = parse_csv(paper_run().out);
  const std::size_t ref = column(csv, "ref_deg"), theta = column(csv, "theta_deg"), err = column(csv, "error_deg");
  const std::size_t u = column(csv, "u_fes"), cur = column(csv, "current_mA"), motor = column(csv, "tau_motor_Nm");
  const std::size_t mode = column(csv, "mode");
  std::size_t motor_rows = 0, fes_rows = 0;
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    const auto& row = csv.rows[k];
    // Shortest round-trip printing: the written numbers satisfy the identity
    // exactly in double arithmetic, so no tolerance is needed.
    ASSERT_EQ(row[err], row[ref] - row[theta]) << "row " << k;
    ASSERT_TRUE(row[mode] == 1.0 || row[mode] == 2.0) << "row " << k;
    if (row[mode] == 2.0) {
      ++fes_rows;
      ASSERT_EQ(row[motor], 0.0) << "row " << k;
    } else {
      ++motor_rows;
      ASSERT_EQ(row[u], 0.0) << "row " << k;
    }
    ASSERT_GE(row[u], 0.0);
    ASSERT_LE(row[u], 1.0);
    ASSERT_EQ(row[cur] == 0.0, row[u] == 0.0) << "row " << k;
    if (row[u] > 0.0) {
      ASSERT_GE(row[cur], 18.1);  // eq 4: I_t + u (I_s − I_t)
      ASSERT_LE(row[cur], 60.0);
    }
  }
  EXPECT_GT(motor_rows, 0u);
  EXPECT_GT(fes_rows, 0u);
}

TEST(KneeSimCsv, ModeChangesAtTheSpecReferenceTicks) {
  const Csv csv = parse_csv(paper_run().out);
  const std::size_t mode = column(csv, "mode");
  std::vector<std::size_t> changes;
  for (std::size_t k = 1; k < csv.rows.size(); ++k)
    if (csv.rows[k][mode] != csv.rows[k - 1][mode]) changes.push_back(k);
  // spec §8: 2762 FES→motor, 3000 →FES, 4000 →motor, 6000 →FES, 7000 →motor, 9000 →FES, 10000 →motor
  EXPECT_EQ(changes, (std::vector<std::size_t>{2762, 3000, 4000, 6000, 7000, 9000, 10000}));
}

TEST(KneeSimCsv, SummaryJsonAgreesWithTheCsv) {
  const fs::path json_path = kWork / "paper_summary.json";
  fs::create_directories(kWork);
  const ProcessResult r = knee_sim({"--config", kPaper, "--summary-json", json_path.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = read_text(json_path);
  const Csv csv = parse_csv(r.out);
  const std::size_t err = column(csv, "error_deg");
  double sum_sq = 0.0;
  for (const auto& row : csv.rows) sum_sq += row[err] * row[err];
  const double rms = std::sqrt(sum_sq / static_cast<double>(csv.rows.size()));
  const std::string key = "\"rms_error_deg\": ";
  const std::size_t at = json.find(key);
  ASSERT_NE(at, std::string::npos) << json;
  const std::size_t end = json.find(',', at);
  const double json_rms = to_double(json.substr(at + key.size(), end - at - key.size()));
  EXPECT_EQ(json_rms, rms);  // same values, same summation order
  EXPECT_LE(json_rms, 1.0);  // spec §8 band
  EXPECT_NE(json.find("\"status\": \"completed\""), std::string::npos);
  EXPECT_NE(json.find("\"tick\": 2762"), std::string::npos);
  EXPECT_NE(json.find("\"rows\": 10001"), std::string::npos);
}

// The integrals of --summary-json (docs/tuning.md) recomputed from the CSV:
// each row's value held until the next row's t, the last row adding nothing.
TEST(KneeSimCsv, SummaryJsonIntegralsAgreeWithTheCsv) {
  const fs::path json_path = kWork / "paper_summary_integrals.json";
  fs::create_directories(kWork);
  const ProcessResult r = knee_sim({"--config", kPaper, "--summary-json", json_path.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = read_text(json_path);
  const auto json_number = [&json](const std::string& name) {
    const std::string key = "\"" + name + "\": ";
    const std::size_t at = json.find(key);
    if (at == std::string::npos) return std::nan("");
    const std::size_t end = json.find_first_of(",\n", at);
    return to_double(json.substr(at + key.size(), end - at - key.size()));
  };
  const Csv csv = parse_csv(r.out);
  const std::size_t t = column(csv, "t_s"), err = column(csv, "error_deg"), mA = column(csv, "current_mA"),
                    u = column(csv, "u_fes"), tau = column(csv, "tau_motor_Nm"), omega = column(csv, "omega_deg_s");
  const double rad = 3.14159265358979323846 / 180.0;
  double ise = 0.0, iae = 0.0, charge = 0.0, energy = 0.0, on = 0.0;
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    const auto& row = csv.rows[k];
    if (row[u] > 0.0) on += 1.0;
    if (k + 1 == csv.rows.size()) break;
    const double dt = csv.rows[k + 1][t] - row[t];
    ise += (row[err] * rad) * (row[err] * rad) * dt;
    iae += std::abs(row[err] * rad) * dt;
    charge += row[mA] * dt;
    energy += std::abs(row[tau] * row[omega] * rad) * dt;
  }
  EXPECT_NEAR(json_number("ise_rad2_s"), ise, 1e-12 * ise) << json;
  EXPECT_NEAR(json_number("iae_rad_s"), iae, 1e-12 * iae) << json;
  EXPECT_NEAR(json_number("stimulation_charge_mC"), charge, 1e-12 * charge) << json;
  EXPECT_NEAR(json_number("motor_energy_J"), energy, 1e-12 * energy) << json;
  EXPECT_NEAR(json_number("fes_duty_fraction"), on / static_cast<double>(csv.rows.size()), 1e-15) << json;
  // The paper run's largest post-ramp error is at a hand-over.
  EXPECT_EQ(json_number("max_abs_error_handover_deg"), json_number("max_abs_error_after_ramp_deg")) << json;
}

TEST(KneeSimCsv, TwoRunsAreByteIdentical) {
  const ProcessResult a = knee_sim({"--config", kPaper});
  const ProcessResult b = knee_sim({"--config", kPaper});
  ASSERT_EQ(a.exit_code, 0);
  ASSERT_EQ(b.exit_code, 0);
  EXPECT_TRUE(a.out == b.out);
  EXPECT_EQ(a.err, b.err);
}

TEST(KneeSimCsv, SetFesOnlyEqualsFesOnlyConfig) {
  const ProcessResult via_set = knee_sim({"--config", kPaper, "--set", "controller.scheduler.type=fes_only"});
  const ProcessResult via_file = knee_sim({"--config", (kSource / "config" / "fes_only.yaml").string()});
  ASSERT_EQ(via_set.exit_code, 0) << via_set.err;
  ASSERT_EQ(via_file.exit_code, 0) << via_file.err;
  EXPECT_FALSE(via_set.out.empty());
  EXPECT_TRUE(via_set.out == via_file.out);
  // spec §8: fes_only ends with fatigue in 0.87–0.93 and never leaves FES.
  const Csv csv = parse_csv(via_file.out);
  const std::size_t mode = column(csv, "mode"), fatigue = column(csv, "fatigue");
  for (const auto& row : csv.rows) ASSERT_EQ(row[mode], 2.0);
  EXPECT_GE(csv.rows.back()[fatigue], 0.87);
  EXPECT_LE(csv.rows.back()[fatigue], 0.93);
}

TEST(KneeSimCsv, SetEqualsEditingTheFile) {
  const Prepared edited_file = edited("kp_edited", [](YamlLines& y) { return y.set("controller.fes_pid.kp", "2.5"); });
  const ProcessResult via_file = knee_sim(edited_file.args);
  const ProcessResult via_set = knee_sim({"--config", kPaper, "--set", "controller.fes_pid.kp=2.5"});
  const ProcessResult paper = paper_run();
  ASSERT_EQ(via_file.exit_code, 0) << via_file.err;
  ASSERT_EQ(via_set.exit_code, 0) << via_set.err;
  EXPECT_TRUE(via_set.out == via_file.out);
  EXPECT_FALSE(via_set.out == paper.out);  // the override did change something
}

TEST(KneeSimCsv, LaterSetWins) {
  const ProcessResult twice = knee_sim({"--config", kPaper, "--set", "controller.fes_pid.kp=9", "--set",
                                        "controller.fes_pid.kp=1.87"});
  ASSERT_EQ(twice.exit_code, 0) << twice.err;
  EXPECT_TRUE(twice.out == paper_run().out);
}

TEST(KneeSimCsv, SineScenarioTracksItsReference) {
  const ProcessResult r = knee_sim({"--config", (kSource / "config" / "sine_tracking.yaml").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = parse_csv(r.out);
  const std::size_t ref = column(csv, "ref_deg");
  double lo = 1e9, hi = -1e9;
  for (const auto& row : csv.rows) {
    lo = std::min(lo, row[ref]);
    hi = std::max(hi, row[ref]);
  }
  EXPECT_LT(lo, hi);  // the reference moves: it is the sine, not a hold
}

// --settle-s moves the start of the "max |error| for t >= …" window and
// nothing else: the sine's initial 40° step drops out of it.
TEST(KneeSimCsv, SettleSetsTheWindowOfThePostRampMaximum) {
  const std::string sine = (kSource / "config" / "sine_tracking.yaml").string();
  const fs::path json_path = kWork / "sine_settle.json";
  fs::create_directories(kWork);
  const ProcessResult plain = knee_sim({"--config", sine});
  const ProcessResult settled = knee_sim({"--config", sine, "--settle-s", "10", "--summary-json", json_path.string()});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  ASSERT_EQ(settled.exit_code, 0) << settled.err;
  EXPECT_EQ(plain.out, settled.out);  // the run itself is unchanged
  const Csv csv = parse_csv(settled.out);
  const std::size_t t = column(csv, "t_s"), err = column(csv, "error_deg");
  double max_after = 0.0, max_all = 0.0;
  for (const auto& row : csv.rows) {
    max_all = std::max(max_all, std::abs(row[err]));
    if (row[t] >= 10.0) max_after = std::max(max_after, std::abs(row[err]));
  }
  const std::string json = read_text(json_path);
  EXPECT_NE(json.find("\"ramp_end_s\": 10,"), std::string::npos) << json;
  const std::string key = "\"max_abs_error_after_ramp_deg\": ";
  const std::size_t at = json.find(key);
  ASSERT_NE(at, std::string::npos) << json;
  EXPECT_EQ(to_double(json.substr(at + key.size(), json.find(',', at) - at - key.size())), max_after);
  EXPECT_LT(max_after, max_all);  // the start-up step is outside the window
}

// The hysteresis scheduler from the command line: FES hands over below
// fatigue_threshold and takes the knee back only at recovery_threshold, with
// no stage structure (stage stays 0).
TEST(KneeSimCsv, HysteresisSwitchesOnFatigueAndRecovery) {
  const ProcessResult r = knee_sim({"--config", kPaper, "--set", "controller.scheduler.type=hysteresis", "--set",
                                    "controller.scheduler.recovery_threshold=0.98"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = parse_csv(r.out);
  const std::size_t mode = column(csv, "mode"), mu_hat = column(csv, "fatigue_estimate"),
                    stage = column(csv, "stage");
  int changes = 0;
  for (std::size_t i = 1; i < csv.rows.size(); ++i) {
    EXPECT_EQ(csv.rows[i][stage], 0.0);
    const double prev = csv.rows[i - 1][mode], now = csv.rows[i][mode];
    if (now == prev) continue;
    ++changes;
    // μ̂ of the switching tick is the one the scheduler read.
    if (now == 1.0) EXPECT_LT(csv.rows[i][mu_hat], 0.95) << "row " << i;
    else EXPECT_GE(csv.rows[i][mu_hat], 0.98) << "row " << i;
  }
  EXPECT_GE(changes, 2);  // at least one rest and one return in 100 s
}

// ---- the motor's old name ------------------------------------------------------------------
// controller.robot_pid and scheduler type robot_only are deprecated aliases
// of controller.motor_pid and motor_only: the same run, one warning line each.
std::vector<std::string> warning_lines(const std::string& err) {
  std::vector<std::string> out;
  for (const std::string& l : split(err, '\n'))
    if (l.rfind("knee_sim: warning: ", 0) == 0) out.push_back(l);
  return out;
}

TEST(KneeSimAlias, RobotPidSectionWarnsOnceAndRunsTheSame) {
  YamlLines y = paper_lines();
  const std::size_t i = y.find("controller.motor_pid");
  y.lines[i] = "  robot_pid:";
  const std::string path = write_work_file("robot_pid.yaml", y.text()).string();
  const ProcessResult r = knee_sim({"--config", path});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(warning_lines(r.err), (std::vector<std::string>{"knee_sim: warning: " + path + ":" + std::to_string(i + 1) +
                                                            ": controller.robot_pid: deprecated alias of controller.motor_pid"}));
  EXPECT_TRUE(r.out == paper_run().out);
  EXPECT_TRUE(warning_lines(paper_run().err).empty()) << paper_run().err;
}

TEST(KneeSimAlias, RobotPidKeyViaSetWarnsOnce) {
  const ProcessResult r = knee_sim({"--config", kPaper, "--set", "controller.robot_pid.kp=231.17"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(warning_lines(r.err),
            (std::vector<std::string>{"knee_sim: warning: " + kPaper +
                                      ": --set controller.robot_pid.kp: deprecated alias of controller.motor_pid.kp"}));
  EXPECT_TRUE(r.out == paper_run().out);
}

TEST(KneeSimAlias, RobotOnlyEqualsMotorOnly) {
  const ProcessResult motor = knee_sim({"--config", kPaper, "--set", "controller.scheduler.type=motor_only"});
  const ProcessResult robot = knee_sim({"--config", kPaper, "--set", "controller.scheduler.type=robot_only"});
  ASSERT_EQ(motor.exit_code, 0) << motor.err;
  ASSERT_EQ(robot.exit_code, 0) << robot.err;
  EXPECT_TRUE(warning_lines(motor.err).empty()) << motor.err;
  EXPECT_EQ(warning_lines(robot.err),
            (std::vector<std::string>{"knee_sim: warning: " + kPaper +
                                      ": --set controller.scheduler.type: robot_only is a deprecated alias of motor_only"}));
  EXPECT_FALSE(motor.out.empty());
  EXPECT_TRUE(motor.out == robot.out);
  const Csv csv = parse_csv(motor.out);
  for (const auto& row : csv.rows) ASSERT_EQ(row[column(csv, "mode")], 1.0);  // motor all the time
}

TEST(KneeSimCli, PrintConfigReferenceListsEveryKey) {
  const ProcessResult r = knee_sim({"--print-config-reference"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  for (const char* key : {"`plant.shank.mass_kg`", "`controller.motor_pid.kp`", "`controller.scheduler.type`",
                          "`simulation.cvode.max_steps`", "`controller.fatigue_observer.mu_min`"})
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
  EXPECT_EQ(r.out, read_text(kSource / "docs" / "config.md"))
      << "docs/config.md is stale: knee_sim --print-config-reference > docs/config.md";
}

TEST(KneeSimRun, NonFiniteStateExitsFourNamingTheTick) {
  // A vanishing inertia makes the robot PD diverge within a tick.
  const ProcessResult r = knee_sim({"--config", kPaper, "--set", "plant.shank.inertia_kgm2=1e-12"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const std::string marker = "not finite at tick ";
  const std::size_t at = r.err.find(marker);
  ASSERT_NE(at, std::string::npos) << r.err;
  const std::size_t tick = std::stoul(r.err.substr(at + marker.size()));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // Rows up to the failing tick were written (ticks 0 … tick−1), then nothing.
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')), kHeader);
  const Csv csv = parse_csv(r.out);
  EXPECT_EQ(csv.rows.size(), tick);
  EXPECT_GE(tick, 1u);
}

TEST(KneeSimCli, VersionAndHelp) {
  const ProcessResult v = knee_sim({"--version"});
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.out.find("knee_sim"), std::string::npos);
  const ProcessResult h = knee_sim({"--help"});
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_NE(h.out.find("--config"), std::string::npos);
  EXPECT_NE(h.out.find("--set"), std::string::npos);
}

#if defined(KNEECTL_HAVE_CVODE)
TEST(KneeSimCli, CvodeAgreesWithRk4) {
  const ProcessResult cv = knee_sim({"--config", kPaper, "--integrator", "cvode"});
  ASSERT_EQ(cv.exit_code, 0) << cv.err;
  const Csv a = parse_csv(paper_run().out);
  const Csv b = parse_csv(cv.out);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  const std::size_t theta = column(a, "theta_deg");
  // spec §6: rk4 and cvode agree to 1e-6 rad on θ
  const double tol_deg = 1e-6 * 180.0 / 3.141592653589793;
  for (std::size_t k = 0; k < a.rows.size(); ++k)
    ASSERT_NEAR(a.rows[k][theta], b.rows[k][theta], tol_deg) << "row " << k;
}
#endif

}  // namespace

// Issue 15: config/tired_patient.yaml runs the fatigue estimator; its
// fatigue_std is a finite number on every row, and a bad estimator or model
// key is one line and exit code 3 with an empty stdout.
namespace {
TEST(KneeSimEstimator, TiredPatientRunsWithAFiniteFatigueStd) {
  const ProcessResult r = knee_sim({"--config", std::string(KNEECTL_SOURCE_DIR) + "/config/tired_patient.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = parse_csv(r.out);
  ASSERT_EQ(csv.rows.size(), 10001u);
  const std::size_t c = column(csv, "fatigue_std");
  for (const auto& row : csv.rows) ASSERT_TRUE(std::isfinite(row[c]) && row[c] >= 0.0);
}

// Issue 20: each setting the review found to validate while unsafe is now
// refused with one line naming the key (or the table file's line), exit 3,
// and nothing on stdout.
TEST(KneeSimSafety, ReviewReproductionsAreRefusedNamingTheKey) {
  fs::create_directories(kWork);
  const std::string table = (kWork / "table_outside_range.csv").string();
  {
    std::ofstream out(table);
    out << "t_s,angle_deg\n0,0\n10,60\n20,95\n";
  }
  const std::string sine = (kSource / "config" / "sine_tracking.yaml").string();
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> must_contain;
  };
  const std::vector<Case> cases = {
      {{"--config", kPaper, "--set", "controller.safety.max_speed_deg_s=30", "--set",
        "controller.safety.fault_damping_Nm_s_rad=200"},
       {"controller.safety.fault_damping_Nm_s_rad", "0.343", "\"200\""}},
      {{"--config", kPaper, "--set", "controller.model.shank.inertia_kgm2=6", "--set",
        "controller.safety.max_speed_deg_s=30", "--set", "controller.safety.fault_damping_Nm_s_rad=200"},
       {"controller.safety.fault_damping_Nm_s_rad", "plant.shank.inertia_kgm2"}},
      {{"--config", kPaper, "--set", "simulation.rate_hz=1"}, {"simulation.rate_hz", "[20, 10000]"}},
      {{"--config", kPaper, "--set", "controller.safety.max_torque_Nm=3.4e38"}, {"controller.safety.max_torque_Nm", "(0, 200]"}},
      {{"--config", kPaper, "--set", "controller.safety.max_speed_deg_s=1e300"}, {"controller.safety.max_speed_deg_s", "(0, 2000]"}},
      {{"--config", kPaper, "--set", "controller.safety.theta_max_deg=1e300"}, {"controller.safety.theta_max_deg", "[-30, 180]"}},
      {{"--config", kPaper, "--set", "controller.safety.theta_margin_deg=1e300"}, {"controller.safety.theta_margin_deg", "[0, 30]"}},
      {{"--config", kPaper, "--set", "controller.safety.max_step_deg=3.4e38"}, {"controller.safety.max_step_deg", "(0, 90]"}},
      {{"--config", kPaper, "--set", "controller.safety.max_torque_rate_Nm_s=1e300"}, {"controller.safety.max_torque_rate_Nm_s"}},
      {{"--config", kPaper, "--set", "controller.safety.max_repeated_samples=4000000000"}, {"controller.safety.max_repeated_samples", "[0, 100]"}},
      {{"--config", kPaper, "--set", "controller.reference.target_deg=120"}, {"controller.reference.target_deg", "range of motion"}},
      {{"--config", kPaper, "--set", "controller.safety.theta_min_deg=5"}, {"controller.safety.theta_min_deg", "0 deg"}},
      {{"--config", sine, "--set", "controller.reference.amplitude_deg=60"}, {"controller.reference.amplitude_deg", "range of motion"}},
      {{"--config", kPaper, "--set", "controller.reference.type=table", "--set", "controller.reference.table_file=" + table},
       {"table_outside_range.csv:4:", "range of motion", "\"20,95\""}},
  };
  for (const Case& c : cases) {
    const ProcessResult r = knee_sim(c.args);
    const std::string what = c.args.back();
    EXPECT_EQ(r.exit_code, 3) << what << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << what;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what << ": " << r.err;
    for (const std::string& m : c.must_contain) EXPECT_NE(r.err.find(m), std::string::npos) << m << " not in: " << r.err;
  }
  // The bounds themselves are accepted.
  for (const std::string set : {"controller.safety.fault_damping_Nm_s_rad=26", "simulation.rate_hz=20",
                                "controller.safety.max_torque_Nm=200", "controller.safety.theta_max_deg=180"}) {
    const ProcessResult r = knee_sim({"--config", kPaper, "--set", set, "--set", "simulation.duration_s=1"});
    EXPECT_EQ(r.exit_code, 0) << set << ": " << r.err;
  }
}

TEST(KneeSimEstimator, BadEstimatorAndModelKeysAreOneLineAndExit3) {
  for (const std::string set : {"controller.estimator.fatigue_noise_per_sqrt_s=-1", "controller.model.muscle.mu_min=1",
                                "controller.fatigue_source=kalman", "controller.model.shank.mass=4"}) {
    const ProcessResult r = knee_sim({"--config", kPaper, "--set", set});
    EXPECT_EQ(r.exit_code, 3) << set << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << set;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << set << ": " << r.err;
  }
}
}  // namespace

// --decimate N (issue 13): the rows of ticks 0, N, 2N, ... and the last,
// byte for byte those of the full CSV; the summary is the full run's.
TEST(KneeSimCsv, DecimateKeepsEveryNthRowAndTheWholeRunsSummary) {
  const std::string json_full = (fs::path(CLI_TEST_WORK_DIR) / "decimate_full.json").string();
  const std::string json_dec = (fs::path(CLI_TEST_WORK_DIR) / "decimate_7.json").string();
  fs::create_directories(CLI_TEST_WORK_DIR);
  const ProcessResult full = knee_sim({"--config", kPaper, "--summary-json", json_full});
  const ProcessResult dec = knee_sim({"--config", kPaper, "--decimate", "7", "--summary-json", json_dec});
  ASSERT_EQ(full.exit_code, 0) << full.err;
  ASSERT_EQ(dec.exit_code, 0) << dec.err;
  std::vector<std::string> all = split(full.out, '\n'), some = split(dec.out, '\n');
  all.pop_back();  // the text ends in a newline
  some.pop_back();
  ASSERT_EQ(all.size(), 10002u);
  std::vector<std::string> expected{all[0]};
  for (std::size_t k = 0; k <= 10000; ++k)
    if (k % 7 == 0 || k == 10000) expected.push_back(all[k + 1]);
  EXPECT_EQ(some, expected);
  EXPECT_EQ(full.err, dec.err);
  std::ifstream a(json_full), b(json_dec);
  const std::string ja((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
  const std::string jb((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(ja.empty());
  EXPECT_EQ(ja, jb);
  for (const char* bad : {"0", "-1", "x"}) {
    const ProcessResult r = knee_sim({"--config", kPaper, "--decimate", bad});
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_TRUE(r.out.empty()) << bad;
  }
}

// config/session_60min.yaml runs (360,001 ticks, the table reference) and
// its CSV's reference follows the table: 60 deg held at 30 s, 0 at rest.
TEST(KneeSimCsv, SixtyMinuteSessionFollowsItsTable) {
  const ProcessResult r =
      knee_sim({"--config", (kSource / "config" / "session_60min.yaml").string(), "--decimate", "500"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = parse_csv(r.out);
  ASSERT_EQ(csv.rows.size(), 721u);
  const std::size_t t = column(csv, "t_s"), ref = column(csv, "ref_deg");
  for (const auto& row : csv.rows) {
    const double in_block = std::fmod(row[t], 120.0);
    if (in_block >= 5.0 && in_block <= 60.0) {
      EXPECT_NEAR(row[ref], 60.0, 1e-12) << row[t];
    }
    if (in_block >= 65.0) {
      EXPECT_EQ(row[ref], 0.0) << row[t];
    }
  }
  EXPECT_NE(r.err.find("reference table, 360001 ticks"), std::string::npos) << r.err;
}
