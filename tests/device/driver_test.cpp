// The ScienceMode4 driver against the fake P24 through a real pty and the
// real serial code, in process (fast: no knee_rt, no pacing).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "device/sciencemode4_driver.hpp"
#include "device/serial_port.hpp"
#include "fake_p24.hpp"

namespace {

using kneectl::StimulatorFault;
using kneectl::test::FakeP24;
using kneectl::test::FakeP24Options;
using kneectl::test::joined;

double wall_s(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Runs the driver at 100 Hz for `seconds`; returns the fault and when it came.
struct Outcome {
  StimulatorFault fault = StimulatorFault::none;
  double fault_s = -1;
  int pulse_changes = 0;  // ticks whose pulse differed from the previous one (the first counts)
};
Outcome drive(FakeP24& fake, double seconds) {
  std::string why;
  auto port = kneectl::SerialPort::open(fake.device_path(), kneectl::kScienceMode4Baud, why);
  EXPECT_TRUE(port) << why;
  if (!port) return {};
  kneectl::StimLog log(std::getenv("KNEECTL_STIM_DEBUG") != nullptr ? stderr : nullptr);
  kneectl::ScienceMode4Driver driver(*port, log);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(driver.start(0.0), StimulatorFault::none);
  const kneectl::StimulationConfig<double> stim{};
  Outcome o;
  double previous_mA = 0;
  for (int k = 0; wall_s(t0) < seconds; ++k) {
    const double t = wall_s(t0);
    const StimulatorFault f = driver.poll(t);
    if (f != StimulatorFault::none && o.fault == StimulatorFault::none) {
      o.fault = f;
      o.fault_s = t;
    }
    const double current_mA = 20.0 + (k / 10) % 20;
    if (k == 0 || current_mA != previous_mA) ++o.pulse_changes;
    previous_mA = current_mA;
    driver.command(stim.pulse(current_mA), t);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  driver.stop(wall_s(t0));
  fake.finish();
  return o;
}

TEST(DriverWithFakeP24, ValidPacketsKeepAliveAndStop) {
  FakeP24 fake;
  const Outcome o = drive(fake, 2.5);
  EXPECT_EQ(o.fault, StimulatorFault::none);
  EXPECT_TRUE(fake.errors().empty()) << joined(fake.errors());
  const auto got = fake.received();
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.front().command, 30);
  EXPECT_EQ(got.back().command, 34);
  double last_keepalive_s = 0;
  int keepalives = 0, updates = 0;
  for (const auto& r : got) {
    if (r.command == 36) {
      EXPECT_LE(r.t_s - last_keepalive_s, 1.0);
      last_keepalive_s = r.t_s;
      ++keepalives;
    }
    if (r.command == 32) {
      ++updates;
      EXPECT_EQ(r.channel, 1);
      EXPECT_EQ(r.pulse_width_us, 300);
      EXPECT_EQ(r.interphase_us, 100);
      EXPECT_EQ(r.period_ms, 25);
    }
  }
  EXPECT_GE(keepalives, 3);
  EXPECT_EQ(updates, o.pulse_changes);  // an Ml_update for every change, and only then
}

TEST(DriverWithFakeP24, ElectrodeErrorIsAFault) {
  FakeP24Options opt;
  opt.electrode_error_at_s = 0.5;
  FakeP24 fake(opt);
  const Outcome o = drive(fake, 1.5);
  EXPECT_EQ(o.fault, StimulatorFault::electrode_error);
  EXPECT_GE(o.fault_s, 0.5);
  EXPECT_LE(o.fault_s, 0.7);  // the next Ml_update's ack says so
  EXPECT_TRUE(fake.errors().empty()) << joined(fake.errors());
  EXPECT_EQ(fake.received().back().command, 34);  // stopped
}

TEST(DriverWithFakeP24, SilenceIsAFaultWithinOneAndAHalfSeconds) {
  FakeP24Options opt;
  opt.silent_from_s = 0.3;
  FakeP24 fake(opt);
  const Outcome o = drive(fake, 2.0);
  EXPECT_EQ(o.fault, StimulatorFault::link_lost);
  EXPECT_LE(o.fault_s - 0.3, 1.5);
}

TEST(DriverWithFakeP24, GarbageAndBadChecksumAreFaults) {
  for (int mode = 0; mode < 2; ++mode) {
    FakeP24Options opt;
    (mode == 0 ? opt.garbage_at_s : opt.bad_checksum_at_s) = 0.3;
    FakeP24 fake(opt);
    const Outcome o = drive(fake, 0.8);
    EXPECT_EQ(o.fault, StimulatorFault::bad_reply) << mode;
    EXPECT_GE(o.fault_s, 0.3) << mode;
  }
}

}  // namespace
