// The ScienceMode4 mid-level driver (host side; docs/stimulator.md): Ml_init
// with stop_all_channels_on_error, Ml_update whenever the pulse on the wire
// changes, Ml_get_current_data as the keep-alive (the device stops about 2 s
// after the last command) and Ml_stop at the end or on a fault. Every ack is
// read and checked: in order, the command's number + 1, the same packet
// number (0–63), a successful result, every channel state OK. A wrong or
// missing ack (bounded wait), an unparsable reply, an electrode error, a
// timeout or low-current state is a stimulator fault, latched, and the
// device is told to stop. Never blocks in command() or poll().
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "sciencemode4.hpp"
#include "serial_port.hpp"
#include "stimulator_device.hpp"

namespace kneectl {

struct ScienceMode4Settings {
  double ack_timeout_s = 0.5;    // an ack later than this: the link is lost (silence → fault within 1.5 s)
  double keepalive_s = 0.5;      // Ml_get_current_data at least this often (the device needs ≤ 2 s)
  double start_timeout_s = 1.0;  // Ml_init's ack
  double stop_timeout_s = 0.2;   // Ml_stop's ack at the end
};

class ScienceMode4Driver final : public StimulatorDevice {
 public:
  ScienceMode4Driver(ByteLink& link, StimLog& log, ScienceMode4Settings settings = {});

  StimulatorFault start(double t_s) override;
  void command(const BiphasicPulse<double>& pulse, double t_s) override;
  StimulatorFault poll(double t_s) override;
  void stop(double t_s) override;

  [[nodiscard]] StimulatorFault fault() const noexcept { return fault_; }

 private:
  struct Pending {
    std::uint16_t command;
    std::uint8_t packet_number;
    double sent_s;
  };

  bool send(std::uint16_t command, std::span<const std::uint8_t> payload, double t_s, const char* event,
            const BiphasicPulse<double>* pulse);
  void read_replies(double t_s, int timeout_ms);
  void handle(const sm4::Packet& p, double t_s);
  void latch(StimulatorFault f, double t_s, const std::string& why);

  ByteLink& link_;
  StimLog& log_;
  ScienceMode4Settings settings_;
  sm4::FrameReader reader_;
  std::array<Pending, sm4::kPacketNumbers> pending_{};  // a ring, oldest first
  std::size_t pending_head_ = 0, pending_count_ = 0;
  std::uint8_t next_packet_number_ = 0;
  std::optional<BiphasicPulse<double>> last_pulse_;  // as on the wire
  double last_keepalive_s_ = 0.0;
  StimulatorFault fault_ = StimulatorFault::none;
  bool stop_sent_ = false;
  std::uint8_t channel_ = 1;
};

}  // namespace kneectl
