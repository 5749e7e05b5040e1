#include "fake_p24.hpp"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace kneectl::test {

namespace {

constexpr std::uint8_t kStart = 0xF0, kStop = 0x0F, kStuff = 0x81, kKey = 0x55;

// CRC-16/CCITT (0x1021, seed 0), table-driven: a second implementation next to the driver's bitwise one.
const std::array<std::uint16_t, 256>& crc_table() {
  static const std::array<std::uint16_t, 256> table = [] {
    std::array<std::uint16_t, 256> t{};
    for (unsigned i = 0; i < 256; ++i) {
      unsigned c = i << 8;
      for (int k = 0; k < 8; ++k) c = (c & 0x8000) ? ((c << 1) ^ 0x1021) : (c << 1);
      t[i] = static_cast<std::uint16_t>(c);
    }
    return t;
  }();
  return table;
}
std::uint16_t crc(const std::uint8_t* b, std::size_t n) {
  std::uint16_t c = 0;
  for (std::size_t i = 0; i < n; ++i) c = static_cast<std::uint16_t>((c << 8) ^ crc_table()[((c >> 8) ^ b[i]) & 0xFF]);
  return c;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void stuff(std::vector<std::uint8_t>& out, std::uint8_t b) {
  if (b == kStart || b == kStop || b == kStuff) {
    out.push_back(kStuff);
    out.push_back(static_cast<std::uint8_t>(b ^ kKey));
  } else {
    out.push_back(b);
  }
}

}  // namespace

FakeP24::FakeP24(FakeP24Options options) : options_(options) {
  master_fd_ = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master_fd_ < 0 || ::grantpt(master_fd_) != 0 || ::unlockpt(master_fd_) != 0)
    throw std::runtime_error("fake P24: no pty");
  slave_path_ = ::ptsname(master_fd_);
  termios t{};
  ::tcgetattr(master_fd_, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(master_fd_, TCSANOW, &t);
  thread_ = std::thread([this] { run(); });
}

FakeP24::~FakeP24() {
  finish();
  if (master_fd_ >= 0) ::close(master_fd_);
}

void FakeP24::finish() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

std::vector<Received> FakeP24::received() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return received_;
}
std::vector<std::string> FakeP24::errors() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return errors_;
}
void FakeP24::error(const std::string& e) {
  std::lock_guard<std::mutex> lock(mutex_);
  errors_.push_back(e);
}

void FakeP24::run() {
  std::vector<std::uint8_t> frame;
  bool in_frame = false;
  bool escaped = false;  // after a stuffing byte the next byte is data
  std::array<std::uint8_t, 512> buf{};
  while (!stop_) {
    pollfd p{master_fd_, POLLIN, 0};
    if (::poll(&p, 1, 5) <= 0 || (p.revents & POLLIN) == 0) {
      if ((p.revents & POLLHUP) != 0) ::usleep(2000);  // the slave is not open (yet / any more)
      continue;
    }
    const ssize_t n = ::read(master_fd_, buf.data(), buf.size());
    if (n <= 0) continue;
    for (ssize_t i = 0; i < n; ++i) {
      const std::uint8_t b = buf[static_cast<std::size_t>(i)];
      if (in_frame && escaped) {
        frame.push_back(b);
        escaped = false;
      } else if (b == kStart) {
        if (in_frame) error("start byte inside a packet");
        frame.assign(1, b);
        in_frame = true;
      } else if (!in_frame) {
        error("byte outside a packet");
      } else {
        frame.push_back(b);
        escaped = b == kStuff;
        if (b == kStop) {
          in_frame = false;
          handle(frame, init_wall_s_ < 0 ? 0.0 : now_s() - init_wall_s_);
        }
      }
    }
  }
}

void FakeP24::handle(const std::vector<std::uint8_t>& f, double t_s) {
  // Framing, length, checksum.
  if (f.size() < 12 || f[1] != kStuff || f[3] != kStuff || f[5] != kStuff || f[7] != kStuff)
    return error("malformed header");
  const unsigned length = (static_cast<unsigned>(f[2] ^ kKey) << 8) | (f[4] ^ kKey);
  if (length != f.size()) return error("length field " + std::to_string(length) + " for " + std::to_string(f.size()));
  const unsigned sent = (static_cast<unsigned>(f[6] ^ kKey) << 8) | (f[8] ^ kKey);
  if (sent != crc(f.data() + 9, f.size() - 10)) return error("bad checksum");
  std::vector<std::uint8_t> body;
  for (std::size_t i = 9; i + 1 < f.size(); ++i) {
    if (f[i] == kStuff) {
      if (i + 2 >= f.size()) return error("stuffing byte before the stop byte");
      body.push_back(static_cast<std::uint8_t>(f[++i] ^ kKey));
    } else {
      body.push_back(f[i]);
    }
  }
  if (body.size() < 2) return error("no command");
  const auto number = static_cast<std::uint8_t>(body[0] >> 2);
  const auto command = static_cast<std::uint16_t>(((body[0] & 3) << 8) | body[1]);
  const std::vector<std::uint8_t> payload(body.begin() + 2, body.end());
  // Packet numbers: each the previous + 1, modulo 64.
  if (last_number_ && number != (*last_number_ + 1) % 64)
    error("packet number " + std::to_string(number) + " after " + std::to_string(*last_number_));
  last_number_ = number;

  Received r{t_s, command, number, 0.0};
  const bool electrode_off = initialised_ && options_.electrode_error_at_s && t_s >= *options_.electrode_error_at_s;
  std::uint8_t result = 0;
  std::vector<std::uint8_t> ack_payload;
  switch (command) {
    case 30:  // Ml_init
      if (payload.size() != 1 || payload[0] != 1) error("ml_init without stop_all_channels_on_error");
      if (initialised_ && !stopped_) error("ml_init twice");
      initialised_ = true;
      stopped_ = false;
      init_wall_s_ = now_s();
      r.t_s = 0.0;
      break;
    case 32: {  // Ml_update
      if (!initialised_ || stopped_) error("ml_update before ml_init or after ml_stop");
      if (payload.empty()) {
        error("ml_update without a payload");
        break;
      }
      std::size_t i = 1;
      int enabled = 0;
      for (int c = 0; c < 8; ++c) {
        if ((payload[0] & (1 << c)) == 0) continue;
        ++enabled;
        r.channel = c + 1;
        if (i + 3 > payload.size()) return error("ml_update too short");
        const int points = (payload[i] >> 4) + 1;
        const int ramp = payload[i] & 0x0F;
        const unsigned shifted = (static_cast<unsigned>(payload[i + 1]) << 8) | payload[i + 2];
        r.period_ms = ((shifted & 0xFFFE) >> 1) / ((shifted & 1) ? 4.0 : 2.0);
        i += 3;
        if (ramp > 15) error("ramp > 15");
        if (r.period_ms < 0.5 || r.period_ms > 16383) error("period out of range");
        if (i + 4u * static_cast<unsigned>(points) > payload.size()) return error("ml_update points missing");
        double charge = 0, total_us = 0;
        for (int k = 0; k < points; ++k, i += 4) {
          const int time_us = (payload[i] << 4) | (payload[i + 1] >> 4);
          const double current = ((((payload[i + 1] & 0x0F) << 6) | (payload[i + 2] >> 2)) - 300) / 2.0;
          if (time_us < 10 || time_us > 4095) error("point time out of range");
          if (std::abs(current) > 130.0) error("current above 130 mA");
          if (k == 0) {
            r.current_mA = current;
            r.pulse_width_us = time_us;
          }
          if (k == 1) r.interphase_us = time_us;
          charge += current * time_us;
          total_us += time_us;
        }
        if (charge != 0.0) error("pulse not charge-balanced");
        if (total_us >= r.period_ms * 1000.0) error("pulse longer than its period");
      }
      if (i != payload.size()) error("ml_update has trailing bytes");
      if (enabled > 1) error("more than one channel enabled");
      if (electrode_off && enabled > 0) result = 10;
      break;
    }
    case 34:  // Ml_stop
      if (!initialised_) error("ml_stop before ml_init");
      stopped_ = true;
      break;
    case 36: {  // Ml_get_current_data
      if (payload.size() != 1 || payload[0] != 4) error("ml_get_current_data: not the channel data");
      ack_payload = {0, 4, static_cast<std::uint8_t>(stopped_ ? 0 : 1), 0, 0, 0, 0};
      if (electrode_off) ack_payload[3] = 0x01;  // channel 1: electrode error
      break;
    }
    default:
      error("unknown command " + std::to_string(command));
      return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    received_.push_back(r);
  }
  if (ack_payload.empty()) ack_payload = {result};
  reply(static_cast<std::uint16_t>(command + 1), number, ack_payload, t_s);
}

void FakeP24::reply(std::uint16_t command, std::uint8_t number, const std::vector<std::uint8_t>& payload, double t_s) {
  if (options_.silent_from_s && t_s >= *options_.silent_from_s) return;
  std::vector<std::uint8_t> out(9, 0);
  stuff(out, static_cast<std::uint8_t>((number << 2) | ((command >> 8) & 3)));
  stuff(out, static_cast<std::uint8_t>(command & 0xFF));
  for (const std::uint8_t b : payload) stuff(out, b);
  out.push_back(kStop);
  std::uint16_t c = crc(out.data() + 9, out.size() - 10);
  if (options_.bad_checksum_at_s && t_s >= *options_.bad_checksum_at_s && !bad_checksum_sent_) {
    bad_checksum_sent_ = true;
    c = static_cast<std::uint16_t>(c ^ 0x0101);
  }
  const auto len = static_cast<std::uint16_t>(out.size());
  out[0] = kStart;
  out[1] = kStuff;
  out[2] = static_cast<std::uint8_t>((len >> 8) ^ kKey);
  out[3] = kStuff;
  out[4] = static_cast<std::uint8_t>((len & 0xFF) ^ kKey);
  out[5] = kStuff;
  out[6] = static_cast<std::uint8_t>((c >> 8) ^ kKey);
  out[7] = kStuff;
  out[8] = static_cast<std::uint8_t>((c & 0xFF) ^ kKey);
  if (options_.garbage_at_s && t_s >= *options_.garbage_at_s && !garbage_sent_) {
    garbage_sent_ = true;
    out = {0x13, 0x37, 0xF0, 0x81, 0x81, 0x0F, 0xAA, 0x55, 0x00, 0xFF};
  }
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::write(master_fd_, out.data() + done, out.size() - done);
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace kneectl::test
