// The ScienceMode4 codec (src/device/sciencemode4.*): CRC, framing, stuffing,
// the mid-level payloads, and the parser's refusals.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "device/sciencemode4.hpp"

namespace {

namespace sm4 = kneectl::sm4;

std::vector<std::uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

TEST(ScienceMode4, CrcIsCcittWithSeedZero) {
  // CRC-16/XMODEM's check value (poly 0x1021, init 0, no reflection).
  EXPECT_EQ(sm4::crc16(bytes("123456789")), 0x31C3);
  EXPECT_EQ(sm4::crc16({}), 0);
}

TEST(ScienceMode4, PacketLayoutAndRoundTrip) {
  const std::vector<std::uint8_t> payload{0x01};
  const auto p = sm4::build_packet(sm4::ml_init, 5, payload);
  // start, 4 length bytes, 4 checksum bytes, N<<2|0, 30, payload, stop
  ASSERT_EQ(p.size(), 13u);
  EXPECT_EQ(p[0], 0xF0);
  EXPECT_EQ(p[1], 0x81);
  EXPECT_EQ(p[2], 0x00 ^ 0x55);
  EXPECT_EQ(p[3], 0x81);
  EXPECT_EQ(p[4], 13 ^ 0x55);
  EXPECT_EQ(p[9], 5 << 2);
  EXPECT_EQ(p[10], 30);
  EXPECT_EQ(p[11], 0x01);
  EXPECT_EQ(p[12], 0x0F);
  const std::uint16_t crc = sm4::crc16(std::span<const std::uint8_t>(p).subspan(9, 3));
  EXPECT_EQ(p[6], (crc >> 8) ^ 0x55);
  EXPECT_EQ(p[8], (crc & 0xFF) ^ 0x55);
  sm4::Packet out;
  ASSERT_EQ(sm4::parse_packet(p, out), sm4::ParseError::none);
  EXPECT_EQ(out.command, sm4::ml_init);
  EXPECT_EQ(out.packet_number, 5);
  ASSERT_EQ(out.payload_size, 1u);
  EXPECT_EQ(out.payload[0], 1);
}

TEST(ScienceMode4, SpecialBytesAreStuffed) {
  const std::vector<std::uint8_t> payload{0xF0, 0x0F, 0x81, 0x42};
  const auto p = sm4::build_packet(sm4::ml_update, 63, payload);
  for (std::size_t i = 1; i + 1 < p.size(); ++i) {
    EXPECT_NE(p[i], 0xF0) << i;
    EXPECT_NE(p[i], 0x0F) << i;
  }
  sm4::Packet out;
  ASSERT_EQ(sm4::parse_packet(p, out), sm4::ParseError::none);
  EXPECT_EQ(out.packet_number, 63);
  ASSERT_EQ(out.payload_size, 4u);
  EXPECT_EQ(std::vector<std::uint8_t>(out.payload.begin(), out.payload.begin() + 4), payload);
}

TEST(ScienceMode4, ParserRefusesBrokenPackets) {
  const auto good = sm4::build_packet(sm4::ml_update_ack, 7, std::vector<std::uint8_t>{0});
  sm4::Packet out;
  auto crc = good;
  crc[8] ^= 0x01;
  EXPECT_EQ(sm4::parse_packet(crc, out), sm4::ParseError::bad_checksum);
  auto body = good;
  body[11] ^= 0x04;  // a payload bit flipped
  EXPECT_EQ(sm4::parse_packet(body, out), sm4::ParseError::bad_checksum);
  auto length = good;
  length[4] ^= 0x01;
  EXPECT_EQ(sm4::parse_packet(length, out), sm4::ParseError::bad_length);
  auto header = good;
  header[3] = 0x00;
  EXPECT_EQ(sm4::parse_packet(header, out), sm4::ParseError::bad_stuffing);
  auto stop = good;
  stop.back() = 0x00;
  EXPECT_EQ(sm4::parse_packet(stop, out), sm4::ParseError::bad_framing);
  EXPECT_EQ(sm4::parse_packet(std::vector<std::uint8_t>{0xF0, 0x0F}, out), sm4::ParseError::too_short);
}

TEST(ScienceMode4, FrameReaderCountsGarbageAndDropsOverlongFrames) {
  sm4::FrameReader r;
  const auto good = sm4::build_packet(sm4::ml_stop_ack, 1, std::vector<std::uint8_t>{0});
  int frames = 0;
  for (const std::uint8_t b : std::vector<std::uint8_t>{0x13, 0x37, 0x0F}) frames += r.push(b) ? 1 : 0;
  EXPECT_EQ(r.garbage_bytes(), 3u);
  for (const std::uint8_t b : good) frames += r.push(b) ? 1 : 0;
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(std::vector<std::uint8_t>(r.frame().begin(), r.frame().end()), good);
  r.push(0xF0);
  for (std::size_t i = 0; i < 2 * sm4::kMaxPacketBytes; ++i) EXPECT_FALSE(r.push(0x42));
  EXPECT_FALSE(r.push(0x0F));
  EXPECT_EQ(r.overlong_frames(), 1u);
}

// A header field is x ^ 0x55 after a stuffing byte, and that may be 0xF0 or
// 0x0F: the reader must take it as data (the vendor's reader does).
TEST(ScienceMode4, HeaderBytesThatLookLikeStartOrStopAreData) {
  int tricky = 0;
  for (unsigned n = 0; n < 64; ++n) {
    for (unsigned b = 0; b < 256; ++b) {
      const auto p = sm4::build_packet(sm4::ml_get_current_data, static_cast<std::uint8_t>(n),
                                       std::vector<std::uint8_t>{static_cast<std::uint8_t>(b)});
      bool special = false;
      for (const std::size_t i : {2u, 4u, 6u, 8u}) special = special || p[i] == 0xF0 || p[i] == 0x0F;
      if (!special) continue;
      ++tricky;
      sm4::FrameReader r;
      int frames = 0;
      for (const std::uint8_t x : p) frames += r.push(x) ? 1 : 0;
      ASSERT_EQ(frames, 1) << n << " " << b;
      ASSERT_EQ(std::vector<std::uint8_t>(r.frame().begin(), r.frame().end()), p);
      sm4::Packet out;
      ASSERT_EQ(sm4::parse_packet(p, out), sm4::ParseError::none) << n << " " << b;
      EXPECT_EQ(out.payload[0], b);
    }
  }
  EXPECT_GT(tricky, 100);  // about 2 in 256 per checksum byte
}

TEST(ScienceMode4, UpdateCarriesTheBiphasicPulse) {
  const kneectl::StimulationConfig<double> c{};
  const auto payload = sm4::ml_update_payload(c.pulse(42.26));  // 42.5 mA on the wire
  sm4::Packet p;
  ASSERT_EQ(sm4::parse_packet(sm4::build_packet(sm4::ml_update, 0, payload), p), sm4::ParseError::none);
  sm4::Update u;
  ASSERT_TRUE(sm4::decode_update(p, u));
  EXPECT_EQ(u.enabled_mask, 0x01);
  const sm4::ChannelUpdate& ch = u.channel[0];
  EXPECT_EQ(ch.points, 3);
  EXPECT_EQ(ch.ramp, 0);
  EXPECT_DOUBLE_EQ(ch.period_ms, 25.0);
  EXPECT_EQ(ch.point[0].time_us, 300);
  EXPECT_DOUBLE_EQ(ch.point[0].current_mA, 42.5);
  EXPECT_EQ(ch.point[1].time_us, 100);
  EXPECT_DOUBLE_EQ(ch.point[1].current_mA, 0.0);
  EXPECT_EQ(ch.point[2].time_us, 300);
  EXPECT_DOUBLE_EQ(ch.point[2].current_mA, -42.5);
  // 0 mA: every channel off.
  EXPECT_EQ(sm4::ml_update_payload(c.pulse(0.0)), std::vector<std::uint8_t>{0});
  kneectl::StimulationConfig<double> other{};
  other.channel = 3;
  other.ramp_pulses = 5;
  other.frequency_hz = 20;
  ASSERT_EQ(sm4::parse_packet(sm4::build_packet(sm4::ml_update, 0, sm4::ml_update_payload(other.pulse(130))), p),
            sm4::ParseError::none);
  ASSERT_TRUE(sm4::decode_update(p, u));
  EXPECT_EQ(u.enabled_mask, 0x04);
  EXPECT_EQ(u.channel[2].ramp, 5);
  EXPECT_DOUBLE_EQ(u.channel[2].period_ms, 50.0);
  EXPECT_DOUBLE_EQ(u.channel[2].point[0].current_mA, 130.0);
}

TEST(ScienceMode4, CurrentDataRoundTripAndRefusals) {
  sm4::CurrentData d;
  d.running_mask = 0x01;
  d.state[0] = sm4::ChannelState::electrode_error;
  d.state[5] = sm4::ChannelState::low_current_error;
  sm4::Packet p;
  ASSERT_EQ(sm4::parse_packet(sm4::build_packet(sm4::ml_get_current_data_ack, 9, sm4::current_data_payload(d)), p),
            sm4::ParseError::none);
  sm4::CurrentData back;
  ASSERT_TRUE(sm4::decode_current_data(p, back));
  EXPECT_EQ(back.state[0], sm4::ChannelState::electrode_error);
  EXPECT_EQ(back.state[5], sm4::ChannelState::low_current_error);
  EXPECT_EQ(back.state[1], sm4::ChannelState::ok);
  p.payload[3] = 0x07;  // an unknown state
  EXPECT_FALSE(sm4::decode_current_data(p, back));
  p.payload_size = 6;
  EXPECT_FALSE(sm4::decode_current_data(p, back));
}

}  // namespace
