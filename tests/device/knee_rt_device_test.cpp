// knee_rt end to end against the fake P24 (issue 22's "Done when"): the real
// binary, the real serial code, a pty. Each run is 2–3 s of real time.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "device/sciencemode4.hpp"
#include "fake_p24.hpp"
#include "process.hpp"

namespace {

using kneectl::test::FakeP24;
using kneectl::test::FakeP24Options;
using kneectl::test::joined;
using kneectl::test::run_process;

const std::string kPaper = std::string(KNEECTL_SOURCE_DIR) + "/config/paper.yaml";
constexpr std::uint32_t kDegraded = 1u << 12;

struct Row {
  double t_s, current_mA;
  int mode;
  std::uint32_t status;
};
std::vector<Row> rows_of(const std::string& csv) {
  std::vector<Row> rows;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) f.push_back(cell);
    if (f.size() < 18) continue;
    rows.push_back({std::stod(f[0]), std::stod(f[9]), std::stoi(f[14]), static_cast<std::uint32_t>(std::stoul(f[16]))});
  }
  return rows;
}

struct LogFault {
  double t_s = -1;
  std::string result;
};
LogFault fault_in(const std::string& log_path) {
  std::ifstream in(log_path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t_s,event,channel,current_mA,pulse_width_us,period_ms,result");
  while (std::getline(in, line)) {
    if (line.find(",fault,") == std::string::npos) continue;
    LogFault f;
    f.t_s = std::stod(line.substr(0, line.find(',')));
    f.result = line.substr(line.rfind(',') + 1);
    return f;
  }
  return {};
}

struct RtRun {
  kneectl::test::ProcessResult process;
  std::vector<Row> rows;
  std::string log_path;
};
RtRun run_rt(FakeP24& fake, const std::string& name, double duration_s) {
  std::filesystem::create_directories(DEVICE_TEST_WORK_DIR);
  RtRun r;
  r.log_path = std::string(DEVICE_TEST_WORK_DIR) + "/" + name + "_stim.csv";
  r.process = run_process({KNEE_RT_PATH, "--config", kPaper, "--duration-s", std::to_string(duration_s),
                           "--stimulator", "sciencemode4:" + fake.device_path(), "--stim-log", r.log_path},
                          60.0);
  fake.finish();
  r.rows = rows_of(r.process.out);
  return r;
}

// After the fault (first degraded row): 0 mA, the motor, degraded, to the end.
std::size_t expect_takeover_after(const RtRun& r, double fault_s) {
  std::size_t first = r.rows.size();
  for (std::size_t k = 0; k < r.rows.size(); ++k)
    if ((r.rows[k].status & kDegraded) != 0) {
      first = k;
      break;
    }
  EXPECT_LT(first, r.rows.size());
  if (first >= r.rows.size() || first == 0) return first;
  // The tick the reply was read before is the first degraded one.
  EXPECT_LE(r.rows[first].t_s, fault_s + 1e-9);
  EXPECT_GE(r.rows[first].t_s, fault_s - 0.1);
  EXPECT_EQ(r.rows[first - 1].mode, 2);  // FES was driving the knee
  EXPECT_EQ(r.rows[first - 1].status & kDegraded, 0u);
  for (std::size_t k = first; k < r.rows.size(); ++k) {
    EXPECT_EQ(r.rows[k].current_mA, 0.0) << k;
    EXPECT_EQ(r.rows[k].mode, 1) << k;
    EXPECT_NE(r.rows[k].status & kDegraded, 0u) << k;
  }
  return first;
}

TEST(KneeRtWithFakeP24, PacketsValidCurrentsEqualKneeSimKeepAliveHolds) {
  FakeP24 fake;
  const RtRun r = run_rt(fake, "valid", 3.0);
  ASSERT_EQ(r.process.exit_code, 0) << r.process.err;
  EXPECT_TRUE(fake.errors().empty()) << joined(fake.errors());
  const auto sim = run_process({KNEE_SIM_PATH, "--config", kPaper, "--set", "simulation.duration_s=3"}, 60.0);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_EQ(r.process.out, sim.out);  // the controller did not notice the device
  // The currents on the wire: knee_sim's current_mA at 0.5 mA, one Ml_update per change.
  std::vector<double> expected;
  for (const Row& row : rows_of(sim.out)) {
    const double wire = kneectl::sm4::wire_current_mA(row.current_mA);
    if (expected.empty() || expected.back() != wire) expected.push_back(wire);
  }
  std::vector<double> on_wire;
  double last_keepalive_s = 0, last_s = 0;
  for (const auto& rec : fake.received()) {
    if (rec.command == 32) on_wire.push_back(rec.current_mA);
    if (rec.command == 36) {
      EXPECT_LE(rec.t_s - last_keepalive_s, 1.0);
      last_keepalive_s = rec.t_s;
    }
    last_s = rec.t_s;
  }
  EXPECT_EQ(on_wire, expected);
  EXPECT_GT(expected.size(), 100u);
  EXPECT_GE(last_s, 2.9);
  EXPECT_LE(last_s - last_keepalive_s, 1.0);
  EXPECT_EQ(fake.received().back().command, 34);  // Ml_stop at the end
  EXPECT_EQ(fault_in(r.log_path).t_s, -1);
}

TEST(KneeRtWithFakeP24, ElectrodeErrorGivesTheMotorInTheTickAfterTheReply) {
  FakeP24Options opt;
  opt.electrode_error_at_s = 1.0;
  FakeP24 fake(opt);
  const RtRun r = run_rt(fake, "electrode", 2.0);
  ASSERT_EQ(r.process.exit_code, 0) << r.process.err;
  const LogFault f = fault_in(r.log_path);
  ASSERT_NE(f.t_s, -1);
  EXPECT_EQ(f.result.rfind("electrode_error", 0), 0u) << f.result;
  expect_takeover_after(r, f.t_s);
  EXPECT_TRUE(fake.errors().empty()) << joined(fake.errors());
  EXPECT_EQ(fake.received().back().command, 34);  // the device was stopped
}

TEST(KneeRtWithFakeP24, SilenceIsAStimulatorFaultWithinOneAndAHalfSeconds) {
  FakeP24Options opt;
  opt.silent_from_s = 1.0;
  FakeP24 fake(opt);
  const RtRun r = run_rt(fake, "silence", 3.0);
  ASSERT_EQ(r.process.exit_code, 0) << r.process.err;
  const LogFault f = fault_in(r.log_path);
  ASSERT_NE(f.t_s, -1);
  EXPECT_EQ(f.result.rfind("link_lost", 0), 0u) << f.result;
  EXPECT_LE(f.t_s - 1.0, 1.5);
  expect_takeover_after(r, f.t_s);
}

TEST(KneeRtWithFakeP24, GarbageOrABadChecksumIsAFaultNotACrash) {
  for (int mode = 0; mode < 2; ++mode) {
    FakeP24Options opt;
    (mode == 0 ? opt.garbage_at_s : opt.bad_checksum_at_s) = 1.0;
    FakeP24 fake(opt);
    const RtRun r = run_rt(fake, mode == 0 ? "garbage" : "checksum", 2.0);
    ASSERT_EQ(r.process.exit_code, 0) << r.process.err;
    EXPECT_EQ(r.process.signal, 0);
    const LogFault f = fault_in(r.log_path);
    ASSERT_NE(f.t_s, -1) << mode;
    EXPECT_EQ(f.result.rfind("bad_reply", 0), 0u) << f.result;
    expect_takeover_after(r, f.t_s);
  }
}

TEST(KneeRtWithFakeP24, BadStimulatorOptionsAreUsageErrors) {
  const auto bad = run_process({KNEE_RT_PATH, "--config", kPaper, "--duration-s", "1", "--stimulator", "rehastim"}, 30);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_TRUE(bad.out.empty());
  const auto missing = run_process(
      {KNEE_RT_PATH, "--config", kPaper, "--duration-s", "1", "--stimulator", "sciencemode4:/nonexistent/tty"}, 30);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("/nonexistent/tty"), std::string::npos);
  EXPECT_TRUE(missing.out.empty());
}

}  // namespace
