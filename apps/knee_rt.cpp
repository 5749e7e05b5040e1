// knee_rt: the same closed loop as knee_sim, paced in real time on a Linux
// host (docs/firmware.md): tick k starts at start + k / rate on
// CLOCK_MONOTONIC (clock_nanosleep with TIMER_ABSTIME), runs the controller on
// the simulated plant and writes knee_sim's CSV row. The controller never
// sees the clock, so the CSV is knee_sim's for the same config and duration,
// bit for bit, however late a wake-up was.
//
//   knee_rt --config FILE --duration-s S [--stats-json F] [--realtime]
//           [--stimulator sim|sciencemode4:DEVICE] [--stim-log FILE.csv]
//
// --stimulator sciencemode4:/dev/ttyUSB0 drives a Hasomed RehaMove3 / P24
// over ScienceMode4 (src/device/, docs/stimulator.md) with every tick's
// pulse; the knee (angle and motor) stays simulated. A stimulator fault is
// reported to the controller before the next tick (motor take-over or all
// off, controller.safety.on_stimulator_fault) and the device is stopped;
// the run goes on. --stim-log writes every command sent and every reply or
// error received. The default, sim, is the simulated stimulator.
//
// --realtime asks for SCHED_FIFO (priority 80) and mlockall(); where the
// system does not permit them, one stderr line says so and the run goes on
// under the default scheduler. The stats (stderr, and JSON with
// --stats-json) are cyclictest's: wake-up latency = the time clock_nanosleep
// returned minus the tick's release, min / mean / p99 / max in µs and a
// histogram, plus the overruns (ticks whose work ran past the next release).
// The figures are reported, not judged.
//
// Exit codes as knee_sim (apps/cli_support.hpp): 0 success; 2 usage (bad
// options, an unwritable --stats-json, integrator cvode); 3 configuration;
// 4 the run failed. Everything that gives 2 or 3 is checked before the first
// CSV byte.
#include <CLI/CLI.hpp>

#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "cli_support.hpp"
#include "device/sciencemode4_driver.hpp"
#include "device/serial_port.hpp"
#include "config/config_loader.hpp"
#include "sim/csv_writer.hpp"
#include "kneectl/closed_loop.hpp"
#include "sim/run_scenario.hpp"
#include "config/scenario_config.hpp"

namespace {

using namespace kneectl::cli;
constexpr const char* kProgram = "knee_rt";

void error_line(const std::string& message) { kneectl::cli::error_line(kProgram, message); }

constexpr int kFifoPriority = 80;
constexpr std::size_t kHistogramBins = 1000;  // 1 µs bins, 0 … 999 µs, then overflow

std::int64_t ns_of(const timespec& t) { return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec; }
timespec timespec_of(std::int64_t ns) {
  timespec t{};
  t.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  t.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return t;
}
std::int64_t now_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return ns_of(t);
}

// Pacing and measurement, allocated before the run.
struct Pacer {
  std::int64_t start_ns = 0;
  std::int64_t period_ns = 0;
  std::uint64_t next_tick = 0;       // the next tick to release
  std::vector<std::int64_t> latency_ns;  // per tick
  std::uint64_t overruns = 0;

  // Waits for tick k's release (once per tick, whichever hook comes first).
  void release(std::uint64_t k) {
    if (k < next_tick) return;
    next_tick = k + 1;
    const std::int64_t target = start_ns + static_cast<std::int64_t>(k) * period_ns;
    if (k > 0 && now_ns() > target) ++overruns;  // tick k−1's work ran past this release
    const timespec t = timespec_of(target);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
    }
    latency_ns.push_back(now_ns() - target);
  }
};

// ClosedLoop's path (closed_loop.hpp): the inner path's answers, each tick
// released by the pacer first.
template <typename Inner>
struct PacedPath {
  Inner& inner;
  Pacer& pacer;
  kneectl::SensorSample<double> sense(std::uint64_t tick, const kneectl::PlantState<double>& x) {
    pacer.release(tick);
    return inner.sense(tick, x);
  }
  bool skip_tick(std::uint64_t tick) {
    pacer.release(tick);
    return inner.skip_tick(tick);
  }
  bool clear_fault_at(std::uint64_t tick) { return inner.clear_fault_at(tick); }
  kneectl::StimulatorFault stimulator_fault_at(std::uint64_t tick)
    requires requires(Inner& i, std::uint64_t t) { i.stimulator_fault_at(t); }
  {
    return inner.stimulator_fault_at(tick);
  }
  kneectl::PlantInput<double> actuate(std::uint64_t tick, const kneectl::PlantInput<double>& u) {
    return inner.actuate(tick, u);
  }
};

// The stimulator on the wire (--stimulator sciencemode4:…): faults are read
// before every tick, and every tick's pulse is sent from the sink.
template <typename Inner>
struct DevicePath {
  Inner& inner;
  kneectl::StimulatorDevice& device;
  const Pacer& pacer;
  double t_s() const { return static_cast<double>(now_ns() - pacer.start_ns) * 1e-9; }
  kneectl::SensorSample<double> sense(std::uint64_t tick, const kneectl::PlantState<double>& x) {
    return inner.sense(tick, x);
  }
  bool skip_tick(std::uint64_t tick) { return inner.skip_tick(tick); }
  bool clear_fault_at(std::uint64_t tick) { return inner.clear_fault_at(tick); }
  kneectl::StimulatorFault stimulator_fault_at(std::uint64_t tick) {
    const kneectl::StimulatorFault f = device.poll(t_s());
    if (f != kneectl::StimulatorFault::none) return f;
    if constexpr (requires { inner.stimulator_fault_at(tick); }) return inner.stimulator_fault_at(tick);
    return kneectl::StimulatorFault::none;
  }
  kneectl::PlantInput<double> actuate(std::uint64_t tick, const kneectl::PlantInput<double>& u) {
    return inner.actuate(tick, u);
  }
};

struct LatencyStats {
  double min_us = 0, mean_us = 0, p99_us = 0, max_us = 0;
  std::vector<std::uint64_t> histogram = std::vector<std::uint64_t>(kHistogramBins, 0);
  std::uint64_t overflow = 0;
};

LatencyStats summarise(const std::vector<std::int64_t>& latency_ns) {
  LatencyStats s;
  if (latency_ns.empty()) return s;
  std::vector<std::int64_t> sorted = latency_ns;
  std::sort(sorted.begin(), sorted.end());
  double sum = 0;
  for (const std::int64_t l : sorted) {
    sum += static_cast<double>(l);
    const std::int64_t us = std::max<std::int64_t>(0, l / 1000);
    if (us < static_cast<std::int64_t>(kHistogramBins))
      ++s.histogram[static_cast<std::size_t>(us)];
    else
      ++s.overflow;
  }
  const std::size_t n = sorted.size();
  const std::size_t p99_index = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(n))) - 1;  // nearest rank
  s.min_us = static_cast<double>(sorted.front()) / 1000.0;
  s.max_us = static_cast<double>(sorted.back()) / 1000.0;
  s.p99_us = static_cast<double>(sorted[p99_index]) / 1000.0;
  s.mean_us = sum / static_cast<double>(n) / 1000.0;
  return s;
}

std::string fixed3(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

struct RealtimeOutcome {
  bool requested = false;
  bool sched_fifo = false;
  bool mlockall = false;
};

RealtimeOutcome ask_realtime(bool requested) {
  RealtimeOutcome r;
  r.requested = requested;
  if (!requested) return r;
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.mlockall = true;
  } else {
    std::fprintf(stderr, "knee_rt: --realtime: mlockall not permitted (%s); memory may page\n", std::strerror(errno));
  }
  sched_param p{};
  p.sched_priority = kFifoPriority;
  if (::sched_setscheduler(0, SCHED_FIFO, &p) == 0) {
    r.sched_fifo = true;
  } else {
    std::fprintf(stderr,
                 "knee_rt: --realtime: SCHED_FIFO priority %d not permitted (%s); running under the default "
                 "scheduler\n",
                 kFifoPriority, std::strerror(errno));
  }
  if (r.sched_fifo && r.mlockall) std::fprintf(stderr, "knee_rt: --realtime: SCHED_FIFO priority %d, memory locked\n", kFifoPriority);
  return r;
}

std::string stats_json(const LatencyStats& s, const Pacer& pacer, const RealtimeOutcome& rt, double rate_hz,
                       const char* status) {
  std::string j = "{\n";
  j += "  \"status\": \"" + std::string(status) + "\",\n";
  j += "  \"ticks\": " + std::to_string(pacer.latency_ns.size()) + ",\n";
  j += "  \"rate_hz\": " + kneectl::cli::shortest(rate_hz) + ",\n";
  j += "  \"clock\": \"CLOCK_MONOTONIC\",\n";
  j += std::string("  \"realtime\": {\"requested\": ") + (rt.requested ? "true" : "false") +
       ", \"sched_fifo\": " + (rt.sched_fifo ? "true" : "false") + ", \"mlockall\": " + (rt.mlockall ? "true" : "false") +
       "},\n";
  j += "  \"latency_us\": {\"min\": " + fixed3(s.min_us) + ", \"mean\": " + fixed3(s.mean_us) +
       ", \"p99\": " + fixed3(s.p99_us) + ", \"max\": " + fixed3(s.max_us) + "},\n";
  j += "  \"overruns\": " + std::to_string(pacer.overruns) + ",\n";
  j += "  \"histogram\": {\"bin_us\": 1, \"bins\": " + std::to_string(kHistogramBins) +
       ", \"overflow\": " + std::to_string(s.overflow) + ", \"counts\": [";
  bool first = true;
  for (std::size_t i = 0; i < s.histogram.size(); ++i) {
    if (s.histogram[i] == 0) continue;
    j += (first ? "" : ", ") + std::string("[") + std::to_string(i) + ", " + std::to_string(s.histogram[i]) + "]";
    first = false;
  }
  j += "]}\n}\n";
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"knee_rt: the knee controller at its rate in real time against the simulated plant; CSV on stdout"};
  std::string config_path;
  std::string duration_text;
  std::string stats_json_path;
  bool realtime = false;
  std::string stimulator = "sim";
  std::string stim_log_path;
  app.add_option("--config", config_path, "scenario YAML file (see config/paper.yaml)")->required();
  app.add_option("--duration-s", duration_text, "simulated and wall-clock duration in seconds")->required();
  app.add_option("--stats-json", stats_json_path, "write the timing statistics as JSON to this file");
  app.add_flag("--realtime", realtime, "ask for SCHED_FIFO and mlockall (reports when not permitted)");
  app.add_option("--stimulator", stimulator, "sim (default) or sciencemode4:DEVICE (RehaMove3 / P24, docs/stimulator.md)");
  app.add_option("--stim-log", stim_log_path, "write every stimulator command and reply as CSV to this file");
  if (const std::optional<int> stop = parse(app, kProgram, argc, argv)) return *stop;
  char* end = nullptr;
  const double duration_s = std::strtod(duration_text.c_str(), &end);
  if (duration_text.empty() || end == nullptr || *end != '\0' || !(duration_s > 0) || !std::isfinite(duration_s)) {
    error_line("--duration-s \"" + duration_text + "\": expected a number of seconds > 0");
    return kExitUsage;
  }

  std::string device_path;
  if (stimulator.rfind("sciencemode4:", 0) == 0) {
    device_path = stimulator.substr(std::string("sciencemode4:").size());
  } else if (stimulator != "sim") {
    error_line("--stimulator \"" + stimulator + "\": expected sim or sciencemode4:DEVICE");
    return kExitUsage;
  }
  if (stimulator != "sim" && device_path.empty()) {
    error_line("--stimulator sciencemode4: expected a device path after the colon");
    return kExitUsage;
  }
  if (!stim_log_path.empty() && device_path.empty()) {
    error_line("--stim-log: needs --stimulator sciencemode4:DEVICE");
    return kExitUsage;
  }

  kneectl::Scenario scenario;
  try {
    scenario = kneectl::load_scenario(config_path, {{"simulation.duration_s", duration_text}});
  } catch (const kneectl::ConfigError& e) {
    // The duration came in as the loader's override: say which option it was.
    std::string message = e.what();
    const std::string as_set = "--set simulation.duration_s";
    if (const std::size_t at = message.find(as_set); at != std::string::npos)
      message.replace(at, as_set.size(), "--duration-s");
    error_line(message);
    return kExitConfig;
  } catch (const std::exception& e) {
    error_line(config_path + ": cannot load: " + e.what());
    return kExitConfig;
  }
  if (scenario.integrator != kneectl::Integrator::rk4) {
    error_line(config_path + ": simulation.integrator: knee_rt runs rk4 only (a fixed cost per tick)");
    return kExitUsage;
  }
  std::FILE* stats_file = nullptr;
  if (!stats_json_path.empty()) {
    stats_file = open_output(kProgram, "--stats-json", stats_json_path);
    if (stats_file == nullptr) return kExitUsage;
  }
  std::FILE* stim_log_file = nullptr;
  if (!stim_log_path.empty()) {
    stim_log_file = open_output(kProgram, "--stim-log", stim_log_path);
    if (stim_log_file == nullptr) {
      if (stats_file != nullptr) std::fclose(stats_file);
      return kExitUsage;
    }
  }
  std::unique_ptr<kneectl::SerialPort> port;
  if (!device_path.empty()) {
    std::string why;
    port = kneectl::SerialPort::open(device_path, kneectl::kScienceMode4Baud, why);
    if (!port) {
      error_line("--stimulator sciencemode4:" + device_path + ": cannot open: " + why);
      if (stats_file != nullptr) std::fclose(stats_file);
      if (stim_log_file != nullptr) std::fclose(stim_log_file);
      return kExitUsage;
    }
  }
  kneectl::StimLog stim_log(stim_log_file);
  std::unique_ptr<kneectl::ScienceMode4Driver> device;
  if (port) {
    device = std::make_unique<kneectl::ScienceMode4Driver>(*port, stim_log);
    const kneectl::StimulatorFault f = device->start(0.0);
    if (f != kneectl::StimulatorFault::none) {
      error_line("--stimulator sciencemode4:" + device_path + ": the device did not start (" +
                 kneectl::to_string(f) + ")");
      if (stats_file != nullptr) std::fclose(stats_file);
      if (stim_log_file != nullptr) std::fclose(stim_log_file);
      return kExitRun;
    }
  }
  for (const std::string& w : scenario.warnings) error_line("warning: " + w);

  const RealtimeOutcome rt = ask_realtime(realtime);
  const std::uint64_t ticks = scenario.loop.duration_ticks + 1;
  Pacer pacer;
  pacer.latency_ns.reserve(ticks);
  pacer.period_ns = static_cast<std::int64_t>(std::llround(1e9 / scenario.rate_hz));

  kneectl::RunResult result;
  {
    // Rows go to a buffer that holds the whole run when it is short (≤ 8 MiB),
    // so stdout is written between ticks only for long runs.
    const std::size_t buffer = static_cast<std::size_t>(std::min<std::uint64_t>(ticks * 600u, 8u << 20));
    kneectl::CsvWriter csv(stdout, buffer);
    csv.write_header();
    kneectl::ClosedLoop<double> loop(scenario.loop);
    kneectl::Rk4Stepper<double> rk4{scenario.loop.substeps};
    const kneectl::StimulationConfig<double>& stimulation = scenario.loop.controller.stimulation;
    const auto sink = [&csv, &device, &pacer, &stimulation](const kneectl::TickRecord<double>& record) {
      if (device) device->command(stimulation.pulse(record.command.current_mA),
                                  static_cast<double>(now_ns() - pacer.start_ns) * 1e-9);
      csv.write_row(record);
    };
    pacer.start_ns = now_ns() + pacer.period_ns;
    // The scenario's fault path (run_scenario.hpp), each tick released by
    // the pacer, and with a device its faults read before every tick.
    result = kneectl::with_fault_path(scenario, [&](auto& inner) {
      PacedPath<std::remove_reference_t<decltype(inner)>> paced{inner, pacer};
      if (!device) return loop.run(rk4, sink, paced);
      DevicePath<decltype(paced)> path{paced, *device, pacer};
      return loop.run(rk4, sink, path);
    });
    if (device) {
      device->stop(static_cast<double>(now_ns() - pacer.start_ns) * 1e-9);
      if (device->fault() != kneectl::StimulatorFault::none)
        error_line(std::string("stimulator fault: ") + kneectl::to_string(device->fault()) +
                   " (stimulation stopped; see --stim-log)");
    }
    if (stim_log_file != nullptr && (std::fclose(stim_log_file) != 0 || !stim_log.ok()))
      error_line("--stim-log " + stim_log_path + ": write failed");
    if (!csv.flush()) {
      error_line("cannot write the CSV to stdout: " + std::string(std::strerror(errno)));
      if (stats_file != nullptr) std::fclose(stats_file);
      return kExitRun;
    }
  }

  const char* status = kneectl::status_name(result.status);
  int exit_code = kExitOk;
  if (result.status != kneectl::RunStatus::completed) {
    exit_code = kExitRun;
    error_line(config_path + ": simulation failed at tick " + std::to_string(result.failed_tick) + " (" + status + ")");
  }
  const LatencyStats s = summarise(pacer.latency_ns);
  std::fprintf(stderr,
               "knee_rt: %zu ticks at %g Hz on CLOCK_MONOTONIC%s: wake-up latency min %.3f, mean %.3f, p99 %.3f, "
               "max %.3f us; %llu overruns\n",
               pacer.latency_ns.size(), scenario.rate_hz, rt.sched_fifo ? " (SCHED_FIFO)" : "", s.min_us, s.mean_us,
               s.p99_us, s.max_us, static_cast<unsigned long long>(pacer.overruns));
  if (stats_file != nullptr) {
    const std::string json = stats_json(s, pacer, rt, scenario.rate_hz, status);
    const bool written = std::fwrite(json.data(), 1, json.size(), stats_file) == json.size();
    if (std::fclose(stats_file) != 0 || !written) {
      error_line("--stats-json " + stats_json_path + ": write failed");
      if (exit_code == kExitOk) exit_code = kExitRun;
    }
  }
  return exit_code;
}
