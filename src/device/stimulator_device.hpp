// A stimulator as knee_rt drives it (docs/stimulator.md): started once, given
// the pulse every tick, polled for faults before every tick, stopped at the
// end. The ScienceMode4 driver is one; a motor drive or an angle sensor would
// get interfaces of their own next to this one.
#pragma once

#include <cstdio>
#include <string>

#include "kneectl/stimulation.hpp"

namespace kneectl {

[[nodiscard]] const char* to_string(StimulatorFault f) noexcept;

// --stim-log: one CSV row per command sent and per reply or error received.
class StimLog {
 public:
  explicit StimLog(std::FILE* out);  // nullptr: no log
  void row(double t_s, const char* event, const BiphasicPulse<double>* pulse, const std::string& result);
  [[nodiscard]] bool ok() const noexcept { return ok_; }

 private:
  std::FILE* out_;
  bool ok_ = true;
};

class StimulatorDevice {
 public:
  virtual ~StimulatorDevice() = default;
  // Brings the device up; none on success (before the first tick).
  virtual StimulatorFault start(double t_s) = 0;
  // This tick's pulse (sent when it changed, plus the keep-alive).
  virtual void command(const BiphasicPulse<double>& pulse, double t_s) = 0;
  // Reads what came back; the first fault found, latched (none while fine).
  virtual StimulatorFault poll(double t_s) = 0;
  // Stops stimulation (at the end; a fault stops it by itself).
  virtual void stop(double t_s) = 0;
};

}  // namespace kneectl
