#include "sciencemode4_driver.hpp"

#include <vector>

namespace kneectl {

const char* to_string(StimulatorFault f) noexcept {
  switch (f) {
    case StimulatorFault::none: return "none";
    case StimulatorFault::electrode_error: return "electrode_error";
    case StimulatorFault::link_lost: return "link_lost";
    case StimulatorFault::bad_reply: return "bad_reply";
    case StimulatorFault::device_error: return "device_error";
  }
  return "unknown";
}

StimLog::StimLog(std::FILE* out) : out_(out) {
  if (out_ != nullptr && std::fputs("t_s,event,channel,current_mA,pulse_width_us,period_ms,result\n", out_) < 0)
    ok_ = false;
}

void StimLog::row(double t_s, const char* event, const BiphasicPulse<double>* pulse, const std::string& result) {
  if (out_ == nullptr) return;
  int n = 0;
  if (pulse != nullptr)
    n = std::fprintf(out_, "%.4f,%s,%u,%.1f,%.0f,%.3f,%s\n", t_s, event, static_cast<unsigned>(pulse->channel),
                     pulse->current_mA, pulse->pulse_width_us, pulse->period_ms, result.c_str());
  else
    n = std::fprintf(out_, "%.4f,%s,,,,,%s\n", t_s, event, result.c_str());
  if (n < 0) ok_ = false;
}

namespace {
const char* command_name(std::uint16_t c) {
  switch (c) {
    case sm4::ml_init: return "ml_init";
    case sm4::ml_update: return "ml_update";
    case sm4::ml_stop: return "ml_stop";
    case sm4::ml_get_current_data: return "ml_get_current_data";
    case sm4::ml_init_ack: return "ml_init_ack";
    case sm4::ml_update_ack: return "ml_update_ack";
    case sm4::ml_stop_ack: return "ml_stop_ack";
    case sm4::ml_get_current_data_ack: return "ml_get_current_data_ack";
    default: return "unknown";
  }
}
bool same_wire_pulse(const BiphasicPulse<double>& a, const BiphasicPulse<double>& b) {
  return a.channel == b.channel && a.ramp_pulses == b.ramp_pulses &&
         sm4::wire_current_mA(a.current_mA) == sm4::wire_current_mA(b.current_mA) &&
         a.pulse_width_us == b.pulse_width_us && a.interphase_us == b.interphase_us && a.period_ms == b.period_ms;
}
}  // namespace

ScienceMode4Driver::ScienceMode4Driver(ByteLink& link, StimLog& log, ScienceMode4Settings settings)
    : link_(link), log_(log), settings_(settings) {}

bool ScienceMode4Driver::send(std::uint16_t command, std::span<const std::uint8_t> payload, double t_s,
                              const char* event, const BiphasicPulse<double>* pulse) {
  if (pending_count_ == pending_.size()) {
    latch(StimulatorFault::link_lost, t_s, "64 commands without an ack");
    return false;
  }
  const std::uint8_t number = next_packet_number_;
  next_packet_number_ = static_cast<std::uint8_t>((next_packet_number_ + 1) % sm4::kPacketNumbers);
  const std::vector<std::uint8_t> packet = sm4::build_packet(command, number, payload);
  log_.row(t_s, event, pulse, "sent #" + std::to_string(number));
  if (!link_.write_all(packet)) {
    latch(StimulatorFault::link_lost, t_s, "write failed");
    return false;
  }
  pending_[(pending_head_ + pending_count_) % pending_.size()] = {command, number, t_s};
  ++pending_count_;
  return true;
}

StimulatorFault ScienceMode4Driver::start(double t_s) {
  const std::vector<std::uint8_t> payload = sm4::ml_init_payload(true);
  if (!send(sm4::ml_init, payload, t_s, "ml_init", nullptr)) return fault_;
  last_keepalive_s_ = t_s;
  // Wait (bounded) for Ml_init's ack before the first tick.
  for (int i = 0; i < 1000 && fault_ == StimulatorFault::none && pending_count_ > 0; ++i) {
    read_replies(t_s, 10);
    t_s += 0.01;
    if (pending_count_ > 0 && t_s - pending_[pending_head_].sent_s > settings_.start_timeout_s)
      latch(StimulatorFault::link_lost, t_s, "no ml_init_ack");
  }
  return fault_;
}

void ScienceMode4Driver::command(const BiphasicPulse<double>& pulse, double t_s) {
  if (fault_ != StimulatorFault::none) return;
  channel_ = pulse.channel;
  BiphasicPulse<double> wire = pulse;
  wire.current_mA = sm4::wire_current_mA(pulse.current_mA);
  if (!last_pulse_ || !same_wire_pulse(*last_pulse_, wire)) {
    const std::vector<std::uint8_t> payload = sm4::ml_update_payload(wire);
    if (!send(sm4::ml_update, payload, t_s, "ml_update", &wire)) return;
    last_pulse_ = wire;
  }
  if (t_s - last_keepalive_s_ >= settings_.keepalive_s) {
    const std::vector<std::uint8_t> payload = sm4::ml_get_current_data_payload();
    if (!send(sm4::ml_get_current_data, payload, t_s, "ml_get_current_data", nullptr)) return;
    last_keepalive_s_ = t_s;
  }
}

StimulatorFault ScienceMode4Driver::poll(double t_s) {
  if (fault_ != StimulatorFault::none) return fault_;
  read_replies(t_s, 0);
  if (fault_ == StimulatorFault::none && pending_count_ > 0 &&
      t_s - pending_[pending_head_].sent_s > settings_.ack_timeout_s)
    latch(StimulatorFault::link_lost, t_s,
          std::string("no ") + command_name(static_cast<std::uint16_t>(pending_[pending_head_].command + 1)) +
              " for #" + std::to_string(pending_[pending_head_].packet_number));
  return fault_;
}

void ScienceMode4Driver::read_replies(double t_s, int timeout_ms) {
  std::array<std::uint8_t, 256> buf{};
  // Bounded: at most 64 reads per call (16 KiB), so a babbling device cannot hold the tick.
  for (int reads = 0; reads < 64 && fault_ == StimulatorFault::none; ++reads) {
    const long n = link_.read_some(buf, reads == 0 ? timeout_ms : 0);
    if (n < 0) {
      latch(StimulatorFault::link_lost, t_s, "read failed");
      return;
    }
    if (n == 0) return;
    const std::uint64_t garbage_before = reader_.garbage_bytes() + reader_.overlong_frames();
    for (long i = 0; i < n && fault_ == StimulatorFault::none; ++i) {
      if (reader_.push(buf[static_cast<std::size_t>(i)])) {
        sm4::Packet p;
        const sm4::ParseError e = sm4::parse_packet(reader_.frame(), p);
        if (e != sm4::ParseError::none) {
          latch(StimulatorFault::bad_reply, t_s, std::string("reply ") + sm4::to_string(e));
          return;
        }
        handle(p, t_s);
      }
    }
    if (fault_ == StimulatorFault::none && reader_.garbage_bytes() + reader_.overlong_frames() != garbage_before)
      latch(StimulatorFault::bad_reply, t_s, "bytes outside a packet");
  }
}

void ScienceMode4Driver::handle(const sm4::Packet& p, double t_s) {
  if (pending_count_ == 0) {
    latch(StimulatorFault::bad_reply, t_s, std::string("unexpected ") + command_name(p.command));
    return;
  }
  const Pending expected = pending_[pending_head_];
  if (p.command != expected.command + 1 || p.packet_number != expected.packet_number) {
    latch(StimulatorFault::bad_reply, t_s,
          std::string("expected ") + command_name(static_cast<std::uint16_t>(expected.command + 1)) + " #" +
              std::to_string(expected.packet_number) + ", got " + command_name(p.command) + " #" +
              std::to_string(p.packet_number));
    return;
  }
  pending_head_ = (pending_head_ + 1) % pending_.size();
  --pending_count_;
  std::uint8_t result = 0;
  if (!sm4::ack_result(p, result)) {
    latch(StimulatorFault::bad_reply, t_s, std::string(command_name(p.command)) + " without a result");
    return;
  }
  if (result == sm4::kResultElectrodeError) {
    latch(StimulatorFault::electrode_error, t_s, std::string(command_name(p.command)) + " result electrode error");
    return;
  }
  if (result != sm4::kResultSuccessful) {
    latch(StimulatorFault::device_error, t_s,
          std::string(command_name(p.command)) + " result " + std::to_string(static_cast<unsigned>(result)));
    return;
  }
  if (p.command == sm4::ml_get_current_data_ack) {
    sm4::CurrentData d;
    if (!sm4::decode_current_data(p, d)) {
      latch(StimulatorFault::bad_reply, t_s, "malformed ml_get_current_data_ack");
      return;
    }
    const sm4::ChannelState s = d.state[static_cast<std::size_t>(channel_ - 1)];
    if (s != sm4::ChannelState::ok) {
      static constexpr const char* kNames[] = {"ok", "electrode_error", "timeout_error", "low_current_error"};
      latch(StimulatorFault::electrode_error, t_s,
            std::string("channel ") + std::to_string(channel_) + " " + kNames[static_cast<int>(s)]);
      return;
    }
  }
  log_.row(t_s, command_name(p.command), nullptr, "ok #" + std::to_string(p.packet_number));
}

void ScienceMode4Driver::latch(StimulatorFault f, double t_s, const std::string& why) {
  if (fault_ != StimulatorFault::none) return;
  fault_ = f;
  log_.row(t_s, "fault", nullptr, std::string(to_string(f)) + ": " + why);
  // Stop at once (no wait: the tick goes on; the device also stops on its
  // own with stop_all_channels_on_error, or 2 s after the last command).
  if (!stop_sent_) {
    stop_sent_ = true;
    const std::vector<std::uint8_t> packet = sm4::build_packet(sm4::ml_stop, next_packet_number_, {});
    log_.row(t_s, "ml_stop", nullptr, "sent #" + std::to_string(next_packet_number_));
    next_packet_number_ = static_cast<std::uint8_t>((next_packet_number_ + 1) % sm4::kPacketNumbers);
    static_cast<void>(link_.write_all(packet));
  }
}

void ScienceMode4Driver::stop(double t_s) {
  if (stop_sent_) return;
  stop_sent_ = true;
  if (!send(sm4::ml_stop, {}, t_s, "ml_stop", nullptr)) return;
  // Wait (bounded) for every ack up to Ml_stop's.
  const double until_s = t_s + settings_.stop_timeout_s;
  while (fault_ == StimulatorFault::none && pending_count_ > 0 && t_s < until_s) {
    read_replies(t_s, 10);
    t_s += 0.01;
  }
  if (fault_ == StimulatorFault::none && pending_count_ > 0) log_.row(t_s, "error", nullptr, "no ml_stop_ack");
}

}  // namespace kneectl
