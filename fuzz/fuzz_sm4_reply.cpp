// The ScienceMode4 reply path (issue 22, src/device/): bytes from the
// stimulator are untrusted. The input is what the device sends back: first
// through the frame reader and packet parser alone, then as the replies a
// ScienceMode4Driver reads while it starts, sends pulses and polls.
// Checks: a parsed packet's fields are in range and re-encode to the same
// bytes when they were canonically stuffed; the decoders stay within the
// payload; the driver never throws, a fault once latched stays (the first
// cause), and after it nothing but one Ml_stop is written.
#include <algorithm>
#include <cstring>
#include <vector>

#include "device/sciencemode4.hpp"
#include "device/sciencemode4_driver.hpp"
#include "fuzz_check.hpp"

namespace {

using kneectl::StimulatorFault;
namespace sm4 = kneectl::sm4;

// Replies come from the input, a chunk per read; writes are recorded.
class ScriptedLink final : public kneectl::ByteLink {
 public:
  ScriptedLink(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool write_all(std::span<const std::uint8_t> bytes) override {
    writes.emplace_back(bytes.begin(), bytes.end());
    return true;
  }
  long read_some(std::span<std::uint8_t> buffer, int /*timeout_ms*/) override {
    if (at_ >= size_) return 0;
    // The chunk length comes from the data too (1 … 64 bytes).
    const std::size_t n = std::min({static_cast<std::size_t>(data_[at_] % 64) + 1, size_ - at_, buffer.size()});
    std::memcpy(buffer.data(), data_ + at_, n);
    at_ += n;
    return static_cast<long>(n);
  }
  std::vector<std::vector<std::uint8_t>> writes;

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

void parse_alone(const std::uint8_t* data, std::size_t size) {
  sm4::FrameReader reader;
  for (std::size_t i = 0; i < size; ++i) {
    if (!reader.push(data[i])) continue;
    const auto frame = reader.frame();
    KNEECTL_FUZZ_CHECK(frame.size() >= 2 && frame.size() <= sm4::kMaxPacketBytes);
    KNEECTL_FUZZ_CHECK(frame.front() == sm4::kStartByte && frame.back() == sm4::kStopByte);
    sm4::Packet p;
    if (sm4::parse_packet(frame, p) != sm4::ParseError::none) continue;
    KNEECTL_FUZZ_CHECK(p.packet_number < 64 && p.command < 1024 && p.payload_size <= sm4::kMaxPayloadBytes);
    const std::vector<std::uint8_t> again =
        sm4::build_packet(p.command, p.packet_number, std::span<const std::uint8_t>(p.payload.data(), p.payload_size));
    // A canonically stuffed frame re-encodes to itself (and is never longer).
    KNEECTL_FUZZ_CHECK(again.size() <= frame.size());
    if (again.size() == frame.size()) KNEECTL_FUZZ_CHECK(std::equal(again.begin(), again.end(), frame.begin()));
    sm4::CurrentData d;
    if (sm4::decode_current_data(p, d)) KNEECTL_FUZZ_CHECK(d.state[0] <= sm4::ChannelState::low_current_error);
    sm4::Update u;
    static_cast<void>(sm4::decode_update(p, u));
    std::uint8_t result = 0;
    KNEECTL_FUZZ_CHECK(sm4::ack_result(p, result) == (p.payload_size > 0));
  }
}

void drive(const std::uint8_t* data, std::size_t size) {
  ScriptedLink link(data, size);
  kneectl::StimLog log(nullptr);
  kneectl::ScienceMode4Driver driver(link, log);
  double t_s = 0.0;
  StimulatorFault first = driver.start(t_s);
  std::size_t writes_at_fault = first != StimulatorFault::none ? link.writes.size() : 0;
  kneectl::StimulationConfig<double> stim{};
  for (int k = 0; k < 300; ++k) {
    t_s += 0.01;
    const StimulatorFault f = driver.poll(t_s);
    if (first != StimulatorFault::none) KNEECTL_FUZZ_CHECK(f == first);
    if (first == StimulatorFault::none && f != StimulatorFault::none) {
      first = f;
      writes_at_fault = link.writes.size();
    }
    driver.command(stim.pulse(20.0 + (k % 7) * 3.0), t_s);
  }
  driver.stop(t_s);
  if (first != StimulatorFault::none) {
    KNEECTL_FUZZ_CHECK(link.writes.size() == writes_at_fault);  // the Ml_stop went out with the fault
    sm4::FrameReader reader;
    sm4::Packet last;
    for (const std::uint8_t b : link.writes.back())
      if (reader.push(b)) KNEECTL_FUZZ_CHECK(sm4::parse_packet(reader.frame(), last) == sm4::ParseError::none);
    KNEECTL_FUZZ_CHECK(last.command == sm4::ml_stop);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  parse_alone(data, size);
  drive(data, size);
  return 0;
}
