// ScienceMode4 mid-level packets (Hasomed RehaMove3 / P24; docs/stimulator.md),
// written from the protocol as the vendor's C library documents it
// (ScienceMode/ScienceMode4_c_library): framing, byte stuffing, the CRC-16
// checksum, packet numbers and the Ml_* commands and acks. Host side only;
// the parser treats every byte from the device as untrusted: bounded
// buffers, every length checked, no allocation per byte.
//
// A packet on the wire:
//   0xF0 | 0x81 L1 0x81 L0 | 0x81 C1 0x81 C0 | stuffed( N<<2|cmd>>8, cmd&0xFF, payload ) | 0x0F
// L = the packet's length in bytes on the wire (start to stop), C = CRC-16
// (polynomial 0x1021, seed 0, MSB first) over the stuffed bytes after the
// header up to the stop byte, both written stuffed (x ^ 0x55 after 0x81).
// In the body a start, stop or stuffing byte x is sent as 0x81, x ^ 0x55.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "kneectl/stimulation.hpp"

namespace kneectl::sm4 {

inline constexpr std::uint8_t kStartByte = 0xF0;
inline constexpr std::uint8_t kStopByte = 0x0F;
inline constexpr std::uint8_t kStuffingByte = 0x81;
inline constexpr std::uint8_t kStuffingKey = 0x55;
inline constexpr std::size_t kHeaderBytes = 11;     // start, length (4), checksum (4), packet number + command (2)
inline constexpr std::size_t kMaxPacketBytes = 512;  // on the wire; the mid-level's largest is far smaller
inline constexpr std::size_t kMaxPayloadBytes = 256;
inline constexpr std::uint8_t kPacketNumbers = 64;  // 0 … 63

// Command numbers; each ack is its command + 1.
enum Command : std::uint16_t {
  ml_init = 30,
  ml_init_ack = 31,
  ml_update = 32,
  ml_update_ack = 33,
  ml_stop = 34,
  ml_stop_ack = 35,
  ml_get_current_data = 36,
  ml_get_current_data_ack = 37,
};

// Results in an ack's first payload byte (the ones the driver tells apart).
inline constexpr std::uint8_t kResultSuccessful = 0;
inline constexpr std::uint8_t kResultElectrodeError = 10;

// Ml_get_current_data's data selection: every channel's state.
inline constexpr std::uint8_t kDataChannels = 4;

enum class ChannelState : std::uint8_t { ok = 0, electrode_error = 1, timeout_error = 2, low_current_error = 3 };

// CRC-16/CCITT as the protocol uses it: polynomial 0x1021, seed 0, no reflection.
[[nodiscard]] std::uint16_t crc16(std::span<const std::uint8_t> bytes) noexcept;

// A whole packet for the wire. Precondition: payload.size() <= kMaxPayloadBytes.
[[nodiscard]] std::vector<std::uint8_t> build_packet(std::uint16_t command, std::uint8_t packet_number,
                                                     std::span<const std::uint8_t> payload);

struct Packet {
  std::uint16_t command = 0;
  std::uint8_t packet_number = 0;
  std::size_t payload_size = 0;
  std::array<std::uint8_t, kMaxPayloadBytes> payload{};
};

enum class ParseError : std::uint8_t {
  none,
  too_short,     // shorter than a header and a stop byte
  too_long,      // more than kMaxPacketBytes
  bad_framing,   // no start byte first, no stop byte last, or a start/stop inside
  bad_stuffing,  // a header field not stuffed, or a stuffing byte before the stop byte
  bad_length,    // the length field is not the packet's length
  bad_checksum,  // the CRC does not match
};
[[nodiscard]] const char* to_string(ParseError e) noexcept;

// One framed packet (start byte to stop byte, as FrameReader gives it).
[[nodiscard]] ParseError parse_packet(std::span<const std::uint8_t> frame, Packet& out) noexcept;

// Cuts a byte stream into frames: from a start byte to the next stop byte
// that does not follow a stuffing byte (the length and checksum fields are
// always stuffed, and their x ^ 0x55 may be 0xF0 or 0x0F).
// Bytes outside a frame are counted as garbage; a frame longer than
// kMaxPacketBytes is dropped whole (counted as overlong). Fixed memory.
class FrameReader {
 public:
  // Feeds one byte; returns true when `frame()` holds a complete frame.
  bool push(std::uint8_t byte) noexcept;
  [[nodiscard]] std::span<const std::uint8_t> frame() const noexcept { return {buffer_.data(), size_}; }
  [[nodiscard]] std::uint64_t garbage_bytes() const noexcept { return garbage_; }
  [[nodiscard]] std::uint64_t overlong_frames() const noexcept { return overlong_; }

 private:
  std::array<std::uint8_t, kMaxPacketBytes> buffer_{};
  std::size_t size_ = 0;
  bool in_frame_ = false;
  bool escaped_ = false;  // the last byte was a stuffing byte
  bool complete_ = false;
  bool overlong_now_ = false;
  std::uint64_t garbage_ = 0;
  std::uint64_t overlong_ = 0;
};

// ---- mid-level payloads --------------------------------------------------------
// A point of a pulse: a time in µs (10 … 4095) and a current in mA (±150, 0.5 mA steps).
struct Point {
  std::uint16_t time_us = 0;
  double current_mA = 0.0;
};

[[nodiscard]] std::vector<std::uint8_t> ml_init_payload(bool stop_all_channels_on_error);
// Ml_update for one channel: enabled with the biphasic pulse's three points
// when its current is > 0, else every channel disabled.
[[nodiscard]] std::vector<std::uint8_t> ml_update_payload(const BiphasicPulse<double>& pulse);
[[nodiscard]] std::vector<std::uint8_t> ml_get_current_data_payload();

// The wire's current for a command: rounded to the protocol's 0.5 mA.
[[nodiscard]] double wire_current_mA(double current_mA) noexcept;

// Ml_update as decoded (the fake device's view, and the tests').
struct ChannelUpdate {
  std::uint8_t ramp = 0;
  double period_ms = 0.0;
  std::uint8_t points = 0;
  std::array<Point, 16> point{};
};
struct Update {
  std::uint8_t enabled_mask = 0;  // bit c-1 = channel c
  std::array<ChannelUpdate, 8> channel{};
};
// False when the payload is too short for what its mask announces.
[[nodiscard]] bool decode_update(const Packet& p, Update& out) noexcept;

// An ack's result (first payload byte); false if there is none.
[[nodiscard]] bool ack_result(const Packet& p, std::uint8_t& result) noexcept;

// Ml_get_current_data_ack with kDataChannels.
struct CurrentData {
  std::uint8_t result = 0;
  std::uint8_t running_mask = 0;  // bit c-1 = channel c stimulating
  std::array<ChannelState, 8> state{};
};
// False unless the payload is a complete channel-data ack with known states.
[[nodiscard]] bool decode_current_data(const Packet& p, CurrentData& out) noexcept;
// Its payload (the fake device's).
[[nodiscard]] std::vector<std::uint8_t> current_data_payload(const CurrentData& d);

}  // namespace kneectl::sm4
