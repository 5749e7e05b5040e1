#include "sciencemode4.hpp"

#include <cmath>

namespace kneectl::sm4 {

namespace {

bool special(std::uint8_t b) noexcept { return b == kStartByte || b == kStopByte || b == kStuffingByte; }

void put_stuffed(std::vector<std::uint8_t>& out, std::uint8_t b) {
  if (special(b)) {
    out.push_back(kStuffingByte);
    out.push_back(static_cast<std::uint8_t>(b ^ kStuffingKey));
  } else {
    out.push_back(b);
  }
}

// A point's four bytes: time (12 bits), current as 2·I + 300 (10 bits), then
// the interpolation mode (0: jump) in bits 5–6 of the last byte.
void put_point(std::vector<std::uint8_t>& out, const Point& p) {
  const auto code = static_cast<std::uint16_t>(std::lround(p.current_mA * 2.0) + 300);
  out.push_back(static_cast<std::uint8_t>(p.time_us >> 4));
  out.push_back(static_cast<std::uint8_t>(((p.time_us << 4) & 0xF0) | ((code >> 6) & 0x0F)));
  out.push_back(static_cast<std::uint8_t>((code << 2) & 0xFC));
  out.push_back(0);
}

Point get_point(const std::uint8_t* b) noexcept {
  Point p;
  p.time_us = static_cast<std::uint16_t>((b[0] << 4) | (b[1] >> 4));
  const int code = ((b[1] & 0x0F) << 6) | (b[2] >> 2);
  p.current_mA = (code - 300) / 2.0;
  return p;
}

}  // namespace

std::uint16_t crc16(std::span<const std::uint8_t> bytes) noexcept {
  std::uint16_t crc = 0;
  for (const std::uint8_t b : bytes) {
    crc = static_cast<std::uint16_t>(crc ^ (b << 8));
    for (int bit = 0; bit < 8; ++bit)
      crc = static_cast<std::uint16_t>((crc & 0x8000) != 0 ? (crc << 1) ^ 0x1021 : crc << 1);
  }
  return crc;
}

std::vector<std::uint8_t> build_packet(std::uint16_t command, std::uint8_t packet_number,
                                       std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> out(9, 0);  // start, length and checksum, filled in below
  out.reserve(kHeaderBytes + 2 * payload.size() + 4);
  put_stuffed(out, static_cast<std::uint8_t>(((packet_number << 2) & 0xFC) | ((command >> 8) & 0x03)));
  put_stuffed(out, static_cast<std::uint8_t>(command & 0xFF));
  for (const std::uint8_t b : payload) put_stuffed(out, b);
  out.push_back(kStopByte);
  const auto length = static_cast<std::uint16_t>(out.size());
  const std::uint16_t crc = crc16(std::span<const std::uint8_t>(out).subspan(9, out.size() - 10));
  out[0] = kStartByte;
  out[1] = kStuffingByte;
  out[2] = static_cast<std::uint8_t>((length >> 8) ^ kStuffingKey);
  out[3] = kStuffingByte;
  out[4] = static_cast<std::uint8_t>((length & 0xFF) ^ kStuffingKey);
  out[5] = kStuffingByte;
  out[6] = static_cast<std::uint8_t>((crc >> 8) ^ kStuffingKey);
  out[7] = kStuffingByte;
  out[8] = static_cast<std::uint8_t>((crc & 0xFF) ^ kStuffingKey);
  return out;
}

const char* to_string(ParseError e) noexcept {
  switch (e) {
    case ParseError::none: return "ok";
    case ParseError::too_short: return "too_short";
    case ParseError::too_long: return "too_long";
    case ParseError::bad_framing: return "bad_framing";
    case ParseError::bad_stuffing: return "bad_stuffing";
    case ParseError::bad_length: return "bad_length";
    case ParseError::bad_checksum: return "bad_checksum";
  }
  return "unknown";
}

ParseError parse_packet(std::span<const std::uint8_t> f, Packet& out) noexcept {
  out = Packet{};
  if (f.size() < kHeaderBytes + 1) return ParseError::too_short;
  if (f.size() > kMaxPacketBytes) return ParseError::too_long;
  if (f.front() != kStartByte || f.back() != kStopByte) return ParseError::bad_framing;
  // The byte after a stuffing byte is data: a header field's x ^ 0x55 may
  // itself be 0xF0 or 0x0F.
  for (std::size_t i = 1; i + 1 < f.size(); ++i) {
    if (f[i] == kStuffingByte) ++i;
    else if (f[i] == kStartByte || f[i] == kStopByte) return ParseError::bad_framing;
  }
  if (f[1] != kStuffingByte || f[3] != kStuffingByte || f[5] != kStuffingByte || f[7] != kStuffingByte)
    return ParseError::bad_stuffing;
  const unsigned length = (static_cast<unsigned>(f[2] ^ kStuffingKey) << 8) | static_cast<unsigned>(f[4] ^ kStuffingKey);
  if (length != f.size()) return ParseError::bad_length;
  const unsigned sent_crc = (static_cast<unsigned>(f[6] ^ kStuffingKey) << 8) | static_cast<unsigned>(f[8] ^ kStuffingKey);
  if (sent_crc != crc16(f.subspan(9, f.size() - 10))) return ParseError::bad_checksum;

  // Unstuff the body (packet number, command, payload) into out.
  std::array<std::uint8_t, 2> head{};
  std::size_t n = 0;  // body bytes so far
  for (std::size_t i = 9; i + 1 < f.size(); ++i) {
    std::uint8_t b = f[i];
    if (b == kStuffingByte) {
      if (i + 2 >= f.size()) return ParseError::bad_stuffing;  // the stop byte cannot be stuffed
      b = static_cast<std::uint8_t>(f[++i] ^ kStuffingKey);
    }
    if (n < 2) {
      head[n] = b;
    } else {
      if (n - 2 >= kMaxPayloadBytes) return ParseError::too_long;
      out.payload[n - 2] = b;
    }
    ++n;
  }
  if (n < 2) return ParseError::too_short;
  out.packet_number = static_cast<std::uint8_t>(head[0] >> 2);
  out.command = static_cast<std::uint16_t>(((head[0] & 0x03) << 8) | head[1]);
  out.payload_size = n - 2;
  return ParseError::none;
}

bool FrameReader::push(std::uint8_t byte) noexcept {
  if (complete_) {
    complete_ = false;
    size_ = 0;
  }
  // After a stuffing byte the next one is data, whatever its value.
  if (in_frame_ && escaped_) {
    escaped_ = false;
    if (size_ >= buffer_.size()) overlong_now_ = true;
    else buffer_[size_++] = byte;
    return false;
  }
  if (byte == kStartByte) {
    if (in_frame_) garbage_ += size_;  // a start inside a frame: the partial one is lost
    in_frame_ = true;
    overlong_now_ = false;
    size_ = 0;
    buffer_[size_++] = byte;
    return false;
  }
  if (!in_frame_) {
    ++garbage_;
    return false;
  }
  if (size_ >= buffer_.size()) {
    overlong_now_ = true;
  } else {
    buffer_[size_++] = byte;
  }
  if (byte == kStuffingByte) escaped_ = true;
  if (byte != kStopByte) return false;
  in_frame_ = false;
  if (overlong_now_) {
    ++overlong_;
    size_ = 0;
    return false;
  }
  complete_ = true;
  return true;
}

std::vector<std::uint8_t> ml_init_payload(bool stop_all_channels_on_error) {
  return {static_cast<std::uint8_t>(stop_all_channels_on_error ? 1 : 0)};
}

double wire_current_mA(double current_mA) noexcept { return std::round(current_mA * 2.0) / 2.0; }

std::vector<std::uint8_t> ml_update_payload(const BiphasicPulse<double>& pulse) {
  const double current_mA = wire_current_mA(pulse.current_mA);
  if (!(current_mA > 0.0)) return {0};  // every channel off
  std::vector<std::uint8_t> out;
  out.push_back(static_cast<std::uint8_t>(1u << (pulse.channel - 1)));
  constexpr std::uint8_t points = 3;
  out.push_back(static_cast<std::uint8_t>(((points - 1) << 4) | (pulse.ramp_pulses & 0x0F)));
  // Period in 0.5 ms steps, shifted left once; bit 0 = the 0.25 ms mode (off).
  const auto half_ms = static_cast<std::uint16_t>(std::lround(pulse.period_ms * 2.0));
  const auto shifted = static_cast<std::uint16_t>(half_ms << 1);
  out.push_back(static_cast<std::uint8_t>(shifted >> 8));
  out.push_back(static_cast<std::uint8_t>(shifted & 0xFE));
  const auto pw = static_cast<std::uint16_t>(std::lround(pulse.pulse_width_us));
  const auto ip = static_cast<std::uint16_t>(std::lround(pulse.interphase_us));
  put_point(out, {pw, current_mA});
  put_point(out, {ip, 0.0});
  put_point(out, {pw, -current_mA});
  return out;
}

std::vector<std::uint8_t> ml_get_current_data_payload() { return {kDataChannels}; }

bool decode_update(const Packet& p, Update& out) noexcept {
  out = Update{};
  if (p.payload_size < 1) return false;
  std::size_t i = 0;
  out.enabled_mask = p.payload[i++];
  for (std::size_t c = 0; c < 8; ++c) {
    if ((out.enabled_mask & (1u << c)) == 0) continue;
    if (i + 3 > p.payload_size) return false;
    ChannelUpdate& ch = out.channel[c];
    ch.points = static_cast<std::uint8_t>((p.payload[i] >> 4) + 1);
    ch.ramp = static_cast<std::uint8_t>(p.payload[i] & 0x0F);
    const unsigned shifted = (static_cast<unsigned>(p.payload[i + 1]) << 8) | p.payload[i + 2];
    ch.period_ms = static_cast<double>((shifted & 0xFFFE) >> 1) / ((shifted & 1) != 0 ? 4.0 : 2.0);
    i += 3;
    if (i + 4u * ch.points > p.payload_size) return false;
    for (std::size_t k = 0; k < ch.points; ++k, i += 4) ch.point[k] = get_point(&p.payload[i]);
  }
  return i == p.payload_size;
}

bool ack_result(const Packet& p, std::uint8_t& result) noexcept {
  if (p.payload_size < 1) return false;
  result = p.payload[0];
  return true;
}

bool decode_current_data(const Packet& p, CurrentData& out) noexcept {
  out = CurrentData{};
  if (p.command != ml_get_current_data_ack || p.payload_size != 7 || p.payload[1] != kDataChannels) return false;
  out.result = p.payload[0];
  out.running_mask = p.payload[2];
  for (std::size_t c = 0; c < 8; ++c) {
    const std::uint8_t byte = p.payload[3 + c / 2];
    const std::uint8_t nibble = (c % 2 == 0) ? (byte & 0x0F) : static_cast<std::uint8_t>(byte >> 4);
    if (nibble > static_cast<std::uint8_t>(ChannelState::low_current_error)) return false;
    out.state[c] = static_cast<ChannelState>(nibble);
  }
  return true;
}

std::vector<std::uint8_t> current_data_payload(const CurrentData& d) {
  std::vector<std::uint8_t> out{d.result, kDataChannels, d.running_mask, 0, 0, 0, 0};
  for (std::size_t c = 0; c < 8; ++c) {
    const auto v = static_cast<std::uint8_t>(d.state[c]);
    out[3 + c / 2] = static_cast<std::uint8_t>(out[3 + c / 2] | (c % 2 == 0 ? v : v << 4));
  }
  return out;
}

}  // namespace kneectl::sm4
