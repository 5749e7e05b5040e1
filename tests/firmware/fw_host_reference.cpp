// Host reference for the firmware test: runs the paper scenario
// (ClosedLoopConfig{}) from the same headers in double (and float, shown for
// information), prints the spec §8 figures in the firmware's format and, with
// --compare FILE, checks what the firmware printed under QEMU against the
// host double run:
//   same run status and tick count, same mode sequence with every switch
//   within 1 tick, RMS error within 0.05°, fatigue band (min and max over
//   t ≥ 30 s) and final fatigue within 1e-3, the C API run on the target
//   bit-identical to the C++ run there, the controller within its 1,024 B.
// With --same-trace A B (issue 14): two firmware outputs (e.g. the run in
// main and the run through the SysTick interrupt path) must have the same
// trace_crc32 over all trace_ticks, i.e. the same bits at every tick, and the
// same figures; the host float run's digest is printed next to them.
// Exit 0 when all hold, 1 otherwise, 2 on usage or unreadable input.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "kneectl/closed_loop.hpp"
#include "kneectl_fw/paper_figures.hpp"

namespace {

constexpr double switch_tolerance_ticks = 1;
constexpr double rms_tolerance_deg = 0.05;
constexpr double fatigue_tolerance = 1e-3;
// HybridController<float> with the firmware-grade estimator built in (issue
// 24; 768 B without it): KNEECTL_CONTROLLER_STORAGE_BYTES in firmware/CMakeLists.txt.
constexpr std::uint64_t controller_budget_bytes = 1024;

template <typename Scalar>
kneectl_fw::PaperFigures<Scalar> run_paper() {
  const kneectl::ClosedLoopConfig<Scalar> config{};
  kneectl::ClosedLoop<Scalar> loop(config);
  auto figures = kneectl_fw::PaperFigures<Scalar>::for_config(config);
  figures.finish(loop.run([&figures](const kneectl::TickRecord<Scalar>& r) { figures.add(r); }));
  return figures;
}

// The host float run's trace digest (paper_figures.hpp).
kneectl_fw::TraceDigest host_float_trace() {
  const kneectl::ClosedLoopConfig<float> config{};
  kneectl::ClosedLoop<float> loop(config);
  kneectl_fw::TraceDigest d;
  loop.run([&d](const kneectl::TickRecord<float>& r) {
    const kneectl::Command<float>& c = r.command;
    d.add(r.state[kneectl::state_index::theta], c.motor_torque_Nm, c.u_fes, c.current_mA,
          static_cast<std::uint32_t>(c.mode), c.status, static_cast<std::uint32_t>(c.fault));
  });
  return d;
}

// The firmware's text: "key value" lines and "switch tick from to" lines.
struct Parsed {
  std::map<std::string, std::string> values;
  std::vector<kneectl_fw::ModeSwitch> switches;
  bool begin = false;
  bool end = false;
};

Parsed parse(std::istream& in) {
  Parsed p;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "kneectl-figures-begin") {
      p.begin = true;
    } else if (key == "kneectl-figures-end") {
      p.end = true;
    } else if (key == "switch") {
      unsigned long long tick = 0;
      unsigned from = 0;
      unsigned to = 0;
      if (ls >> tick >> from >> to)
        p.switches.push_back({tick, static_cast<std::uint8_t>(from), static_cast<std::uint8_t>(to)});
    } else if (!key.empty()) {
      std::string value;
      ls >> value;
      p.values[key] = value;
    }
  }
  return p;
}

struct Checker {
  const Parsed& fw;
  bool ok = true;

  bool number(const std::string& key, double& out) {
    const auto it = fw.values.find(key);
    if (it == fw.values.end()) {
      std::printf("FAIL  %s missing from the firmware output\n", key.c_str());
      ok = false;
      return false;
    }
    char* end = nullptr;
    out = std::strtod(it->second.c_str(), &end);
    if (end == it->second.c_str() || *end != '\0' || !std::isfinite(out)) {
      std::printf("FAIL  %s = \"%s\" is not a number\n", key.c_str(), it->second.c_str());
      ok = false;
      return false;
    }
    return true;
  }

  void near(const std::string& key, double host, double host_float, double tolerance) {
    double target = 0;
    if (!number(key, target)) return;
    const bool pass = std::fabs(target - host) <= tolerance;
    std::printf("%s  %-26s firmware %.7f  host double %.7f  (host float %.7f)  |diff| %.2e <= %.0e\n",
                pass ? "ok  " : "FAIL", key.c_str(), target, host, host_float, std::fabs(target - host), tolerance);
    ok = ok && pass;
  }

  void equal(const std::string& key, double expected) {
    double target = 0;
    if (!number(key, target)) return;
    const bool pass = target == expected;
    std::printf("%s  %-26s firmware %.0f  expected %.0f\n", pass ? "ok  " : "FAIL", key.c_str(), target, expected);
    ok = ok && pass;
  }

  void at_most(const std::string& key, double limit) {
    double target = 0;
    if (!number(key, target)) return;
    const bool pass = target <= limit;
    std::printf("%s  %-26s firmware %.0f  <= %.0f\n", pass ? "ok  " : "FAIL", key.c_str(), target, limit);
    ok = ok && pass;
  }
};

// --same-trace: see the file comment.
int same_trace(const char* program, const char* a_path, const char* b_path) {
  std::ifstream a_in(a_path);
  std::ifstream b_in(b_path);
  if (!a_in || !b_in) {
    std::fprintf(stderr, "%s: cannot read %s or %s\n", program, a_path, b_path);
    return 2;
  }
  const Parsed a = parse(a_in);
  const Parsed b = parse(b_in);
  const auto value = [](const Parsed& p, const char* key) {
    const auto it = p.values.find(key);
    return it == p.values.end() ? std::string() : it->second;
  };
  const kneectl_fw::TraceDigest host = host_float_trace();
  char host_crc[16];
  std::snprintf(host_crc, sizeof host_crc, "0x%08x", static_cast<unsigned>(host.crc));
  std::printf("trace_crc32 %s (%s ticks) %s\n", value(a, "trace_crc32").c_str(), value(a, "trace_ticks").c_str(), a_path);
  std::printf("trace_crc32 %s (%s ticks) %s\n", value(b, "trace_crc32").c_str(), value(b, "trace_ticks").c_str(), b_path);
  std::printf("trace_crc32 %s (%llu ticks) host float run (information: the target's libm may round differently)\n",
              host_crc, static_cast<unsigned long long>(host.ticks));
  bool ok = !value(a, "trace_crc32").empty() && value(a, "trace_crc32") == value(b, "trace_crc32") &&
            !value(a, "trace_ticks").empty() && value(a, "trace_ticks") == value(b, "trace_ticks");
  const char* keys[] = {"run_status", "ticks_recorded", "rms_error_deg", "fatigue_min_after_30s",
                        "fatigue_max_after_30s", "fatigue_end", "max_error_after_ramp_deg", "switches"};
  for (const char* key : keys) {
    if (value(a, key).empty() || value(a, key) != value(b, key)) {
      std::printf("FAIL  %s: %s vs %s\n", key, value(a, key).c_str(), value(b, key).c_str());
      ok = false;
    }
  }
  if (a.switches.size() != b.switches.size()) ok = false;
  for (std::size_t i = 0; ok && i < a.switches.size(); ++i)
    ok = a.switches[i].tick == b.switches[i].tick && a.switches[i].to == b.switches[i].to;
  std::printf(ok ? "same bits at every tick\n" : "the two runs DIFFER\n");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const auto host = run_paper<double>();
  const auto host_float = run_paper<float>();
  const auto put = [](const char* s) { std::fputs(s, stdout); };
  std::printf("host double run:\n");
  kneectl_fw::write_figures(host, put);
  if (argc == 1) return 0;
  if (argc == 4 && std::string(argv[1]) == "--same-trace") return same_trace(argv[0], argv[2], argv[3]);
  if (argc != 3 || std::string(argv[1]) != "--compare") {
    std::fprintf(stderr, "usage: %s [--compare FIRMWARE_OUTPUT | --same-trace OUTPUT_A OUTPUT_B]\n", argv[0]);
    return 2;
  }
  std::ifstream in(argv[2]);
  if (!in) {
    std::fprintf(stderr, "%s: cannot read %s\n", argv[0], argv[2]);
    return 2;
  }
  const Parsed fw = parse(in);
  if (!fw.begin || !fw.end) {
    std::fprintf(stderr, "%s: %s has no complete figures block\n", argv[0], argv[2]);
    return 2;
  }

  std::printf("\nfirmware (float, Cortex-M4F under QEMU) against the host double run:\n");
  Checker c{fw};
  c.equal("run_status", host.run_status);
  c.equal("ticks_recorded", static_cast<double>(host.samples));
  c.near("rms_error_deg", host.rms_error_deg(), host_float.rms_error_deg(), rms_tolerance_deg);
  c.near("fatigue_min_after_30s", host.fatigue_min_after_30s, host_float.fatigue_min_after_30s, fatigue_tolerance);
  c.near("fatigue_max_after_30s", host.fatigue_max_after_30s, host_float.fatigue_max_after_30s, fatigue_tolerance);
  c.near("fatigue_end", host.fatigue_end, host_float.fatigue_end, fatigue_tolerance);
  double max_error = 0;
  if (c.number("max_error_after_ramp_deg", max_error))
    std::printf("info  %-26s firmware %.5f  host double %.5f  (reported, no tolerance in the spec)\n",
                "max_error_after_ramp_deg", max_error, host.max_error_after_ramp_deg);
  c.equal("switches_dropped", 0);
  // The interrupt-path firmware (fw_rt*, issue 14) runs only the C API; its
  // identity with the C++ loop is --same-trace's check.
  if (fw.values.count("rt_ticks") == 0) c.equal("capi_matches_cpp", 1);
  c.at_most("sizeof_controller_bytes", controller_budget_bytes);

  if (host.switches_dropped != 0 || fw.switches.size() != host.switch_count) {
    std::printf("FAIL  mode switches: firmware %zu, host %u\n", fw.switches.size(), host.switch_count);
    c.ok = false;
  }
  const std::size_t n = std::min<std::size_t>(fw.switches.size(), host.switch_count);
  for (std::size_t i = 0; i < n; ++i) {
    const kneectl_fw::ModeSwitch& f = fw.switches[i];
    const kneectl_fw::ModeSwitch& h = host.switches[i];
    const double diff = std::fabs(static_cast<double>(f.tick) - static_cast<double>(h.tick));
    const bool pass = f.from == h.from && f.to == h.to && diff <= switch_tolerance_ticks;
    std::printf("%s  switch %zu  firmware tick %llu %u->%u  host tick %llu %u->%u\n", pass ? "ok  " : "FAIL", i,
                static_cast<unsigned long long>(f.tick), f.from, f.to, static_cast<unsigned long long>(h.tick),
                h.from, h.to);
    c.ok = c.ok && pass;
  }
  std::printf(c.ok ? "firmware matches the host run\n" : "firmware DIFFERS from the host run\n");
  return c.ok ? 0 : 1;
}
