// What the core's float-and-double tests share, so each file says only what it
// tests: the two Scalars every typed suite runs with, degrees to radians, and
// the sensor samples the supervisor's tests feed, a controller config per
// scheduler.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <numbers>

#include "kneectl/controller.hpp"
#include "kneectl/safety_supervisor.hpp"

namespace kneectl::test {

// Every core behaviour holds in double (the host) and float (the firmware).
using Scalars = ::testing::Types<double, float>;

template <typename Scalar>
constexpr Scalar deg(double d) {
  return static_cast<Scalar>(d * std::numbers::pi / 180.0);
}

// A sample with or without a sensor counter (SensorSample's defaults otherwise).
template <typename Scalar>
SensorSample<Scalar> sample(Scalar theta_rad, std::uint32_t sequence = 0, bool has_sequence = false) {
  SensorSample<Scalar> s{};
  s.theta_rad = theta_rad;
  s.sequence = sequence;
  s.has_sequence = has_sequence;
  return s;
}

// A counted sample that reports `missed_ticks` periods passed without one.
template <typename Scalar>
SensorSample<Scalar> counted(Scalar theta_rad, std::uint32_t sequence, std::uint32_t missed_ticks = 0) {
  SensorSample<Scalar> s = sample(theta_rad, sequence, true);
  s.missed_ticks = missed_ticks;
  return s;
}

// The default controller under one scheduler.
template <typename Scalar>
ControllerConfig<Scalar> config_for(SchedulerType type) {
  ControllerConfig<Scalar> c{};
  c.scheduler.type = type;
  return c;
}

}  // namespace kneectl::test
