#include "run_table.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <ostream>
#include <sstream>
#include <stdexcept>

#ifndef KNEECTL_KNEE_SIM
#error "KNEECTL_KNEE_SIM (path of the knee_sim binary) must be defined by CMake"
#endif
#ifndef KNEECTL_SOURCE_DIR
#error "KNEECTL_SOURCE_DIR must be defined by CMake"
#endif

namespace kneectl::regression {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

double parse_number(const std::string& s) {
  if (s.empty()) return kNaN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return (end != nullptr && *end == '\0') ? v : kNaN;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

std::string format_double(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

std::size_t Table::column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) throw std::runtime_error("CSV has no column '" + name + "'");
  return static_cast<std::size_t>(it - header.begin());
}

Table parse_csv(const std::string& csv_text, const std::string& what) {
  Table t;
  std::istringstream in(csv_text);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(what + ": empty CSV (no header)");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  t.header = split(line, ',');
  t.text.resize(t.header.size());
  t.values.resize(t.header.size());
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> fields = split(line, ',');
    if (fields.size() != t.header.size())
      throw std::runtime_error(what + ": line " + std::to_string(line_no) + " has " + std::to_string(fields.size()) +
                               " fields, header has " + std::to_string(t.header.size()));
    for (std::size_t c = 0; c < fields.size(); ++c) {
      t.text[c].push_back(fields[c]);
      t.values[c].push_back(parse_number(fields[c]));
    }
  }
  return t;
}

Table read_csv_file(const std::string& path) { return parse_csv(read_file(path), path); }

namespace {
SimRun run_command(const std::string& command, const std::string& tag) {
  SimRun run;
  const std::string err_path =
      std::filesystem::temp_directory_path().string() + "/kneectl_regression_" + tag + "_" + std::to_string(::getpid()) + ".err";
  run.command = command;
  const std::string full = run.command + " 2>" + shell_quote(err_path);
  std::FILE* pipe = ::popen(full.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("popen failed for: " + run.command);
  char buf[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) run.stdout_text.append(buf, n);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  try {
    run.stderr_text = read_file(err_path);
  } catch (const std::runtime_error&) {
  }
  std::remove(err_path.c_str());
  return run;
}
}  // namespace

SimRun run_knee_sim(const std::string& scenario, const std::string& extra_args) {
  std::string command = shell_quote(KNEECTL_KNEE_SIM) + " --config " + shell_quote(KNEECTL_SOURCE_DIR "/config/paper.yaml");
  if (scenario != "paper") command += " --set controller.scheduler.type=" + scenario;
  if (!extra_args.empty()) command += " " + extra_args;
  return run_command(command, scenario);
}

SimRun run_knee_sim_config(const std::string& config_file) {
  return run_command(shell_quote(KNEECTL_KNEE_SIM) + " --config " +
                         shell_quote(std::string(KNEECTL_SOURCE_DIR "/config/") + config_file),
                     "config");
}

bool Band::reported_only() const { return low == -kInf && high == kInf; }

// Appended, not "literal" + std::string: g++ 12 at -O2/-O3 reports a false
// -Wrestrict inside the std::string::insert that form inlines (GCC bug 105329).
std::string Band::describe() const {
  if (reported_only()) return "reported, no band";
  if (exact()) return std::string("== ").append(format_double(low));
  if (low == -kInf) return std::string("<= ").append(format_double(high));
  if (high == kInf) return std::string(">= ").append(format_double(low));
  return std::string("[").append(format_double(low)).append(", ").append(format_double(high)).append("]");
}

void PrintTo(const Band& band, std::ostream* os) { *os << band.id << " " << band.describe(); }

std::string bands_path() { return KNEECTL_SOURCE_DIR "/tests/data/paper_bands.psv"; }

std::vector<Band> read_bands(const std::string& path) {
  std::vector<Band> bands;
  std::istringstream in(read_file(path));
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    std::vector<std::string> f = split(t, '|');
    if (f.size() != 8)
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected 8 '|'-separated fields, got " +
                               std::to_string(f.size()));
    for (std::string& s : f) s = trim(s);
    auto bound = [&](const std::string& s, double unbounded) {
      if (s == "-") return unbounded;
      const double v = parse_number(s);
      if (std::isnan(v))
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": bound '" + s + "' is not a number or '-'");
      return v;
    };
    bands.push_back(Band{f[0], f[1], f[2], f[3], f[4], bound(f[5], -kInf), bound(f[6], kInf), f[7]});
  }
  return bands;
}

Figure metric(const Table& run, const std::string& id) {
  const std::vector<double>& t = run.col("t_s");
  const std::size_t n = t.size();
  if (n == 0) return {kNaN, "no rows"};
  const std::vector<double>& mode = run.col("mode");

  auto min_max_from = [&](const std::string& column, double t_from, bool want_min) -> Figure {
    const std::vector<double>& v = run.col(column);
    double best = kNaN;
    double at = kNaN;
    for (std::size_t r = 0; r < n; ++r) {
      if (!(t[r] >= t_from)) continue;
      if (std::isnan(best) || (want_min ? v[r] < best : v[r] > best)) {
        best = v[r];
        at = t[r];
      }
    }
    return {best, std::isnan(at) ? std::string("no rows") : "at t = " + format_double(at) + " s"};
  };
  // Rows where mode changes from `from` to `to` (to == 0: any change).
  auto changes = [&](int from, int to) {
    std::vector<std::size_t> rows;
    for (std::size_t r = 1; r < n; ++r) {
      if (mode[r] == mode[r - 1]) continue;
      if (to == 0 || (mode[r - 1] == from && mode[r] == to)) rows.push_back(r);
    }
    return rows;
  };

  if (id == "rms_error_deg") {
    const std::vector<double>& e = run.col("error_deg");
    double sum = 0.0;
    for (const double v : e) sum += v * v;
    return {std::sqrt(sum / static_cast<double>(n)), "over " + std::to_string(n) + " rows"};
  }
  if (id == "fatigue_min_from_30s") return min_max_from("fatigue", 30.0, true);
  if (id == "fatigue_max_from_30s") return min_max_from("fatigue", 30.0, false);
  if (id == "fatigue_min") return min_max_from("fatigue", -kInf, true);
  if (id == "fatigue_estimate_min") return min_max_from("fatigue_estimate", -kInf, true);
  if (id == "fatigue_end") return {run.col("fatigue").back(), "at t = " + format_double(t.back()) + " s"};
  if (id == "max_error_from_5s_deg") {
    const std::vector<double>& e = run.col("error_deg");
    double best = kNaN;
    double at = kNaN;
    for (std::size_t r = 0; r < n; ++r) {
      if (!(t[r] >= 5.0)) continue;
      if (std::isnan(best) || std::fabs(e[r]) > best) {
        best = std::fabs(e[r]);
        at = t[r];
      }
    }
    return {best, "at t = " + format_double(at) + " s"};
  }
  if (id == "switch_count") return {static_cast<double>(changes(0, 0).size()), ""};
  if (id == "first_fes_to_motor_s") {
    const auto rows = changes(2, 1);
    return rows.empty() ? Figure{kNaN, "no FES->motor switch"}
                        : Figure{t[rows.front()], "row " + std::to_string(rows.front())};
  }
  if (id == "motor_to_fes_count") {
    std::string list;
    for (const std::size_t r : changes(1, 2)) list += (list.empty() ? "at " : ", ") + format_double(t[r]) + " s";
    return {static_cast<double>(changes(1, 2).size()), list};
  }
  const std::string m2f = "motor_to_fes_";
  if (id.rfind(m2f, 0) == 0 && id.size() > m2f.size() + 2 && id.substr(id.size() - 2) == "_s") {
    const std::size_t k = std::stoul(id.substr(m2f.size(), id.size() - m2f.size() - 2));
    const auto rows = changes(1, 2);
    if (k == 0 || k > rows.size())
      return {kNaN, "only " + std::to_string(rows.size()) + " motor->FES switches"};
    return {t[rows[k - 1]], "row " + std::to_string(rows[k - 1])};
  }
  const std::string stage_prefix = "stage";
  const std::string stage_suffix = "_fes_to_motor_s";
  if (id.rfind(stage_prefix, 0) == 0 && id.size() > stage_prefix.size() + stage_suffix.size() &&
      id.substr(id.size() - stage_suffix.size()) == stage_suffix) {
    const double stage_number =
        std::stod(id.substr(stage_prefix.size(), id.size() - stage_prefix.size() - stage_suffix.size()));
    const std::vector<double>& stage = run.col("stage");
    for (const std::size_t r : changes(2, 1))
      if (stage[r] == stage_number - 1.0) return {t[r], "row " + std::to_string(r)};
    return {kNaN, "no FES->motor switch in stage " + format_double(stage_number)};
  }
  throw std::runtime_error("unknown figure id '" + id + "'");
}

}  // namespace kneectl::regression
