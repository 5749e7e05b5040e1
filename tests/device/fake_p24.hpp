// A fake Hasomed P24 for the tests (docs/stimulator.md): it opens a pty,
// reads what the driver writes to the other side, validates every packet
// (framing, length, checksum, packet numbers, ranges, command order), acks
// it, and records what it received. Its decoding is its own (a table CRC,
// its own unstuffing), not the driver's, so one mistake cannot hide in both.
// It can be told to raise an electrode error at t, stop answering, send
// garbage, or send a bad checksum. Times are seconds since its Ml_init.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace kneectl::test {

struct FakeP24Options {
  std::optional<double> electrode_error_at_s;  // channel states and update results say electrode error
  std::optional<double> silent_from_s;         // no more acks
  std::optional<double> garbage_at_s;          // the next ack is replaced by garbage
  std::optional<double> bad_checksum_at_s;     // the next ack carries a wrong checksum
};

struct Received {
  double t_s;
  std::uint16_t command;
  std::uint8_t packet_number;
  double current_mA;  // Ml_update: the enabled channel's first point (0 when none is enabled)
  double pulse_width_us = 0, interphase_us = 0, period_ms = 0;
  int channel = 0;
};

class FakeP24 {
 public:
  explicit FakeP24(FakeP24Options options = {});
  ~FakeP24();
  FakeP24(const FakeP24&) = delete;
  FakeP24& operator=(const FakeP24&) = delete;

  [[nodiscard]] const std::string& device_path() const noexcept { return slave_path_; }
  // Stops the thread; then received() and errors() are final.
  void finish();
  [[nodiscard]] std::vector<Received> received() const;
  // Every protocol violation seen, one line each (empty: all packets valid).
  [[nodiscard]] std::vector<std::string> errors() const;

 private:
  void run();
  void handle(const std::vector<std::uint8_t>& frame, double t_s);
  void reply(std::uint16_t command, std::uint8_t packet_number, const std::vector<std::uint8_t>& payload, double t_s);
  void error(const std::string& e);

  FakeP24Options options_;
  int master_fd_ = -1;
  std::string slave_path_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::vector<Received> received_;
  std::vector<std::string> errors_;
  // protocol state (thread only)
  bool initialised_ = false;
  bool stopped_ = false;
  std::optional<std::uint8_t> last_number_;
  bool garbage_sent_ = false, bad_checksum_sent_ = false;
  double init_wall_s_ = -1;
};

// The fake's complaints (errors()) one per line, for a failure message.
inline std::string joined(const std::vector<std::string>& lines) {
  std::string all;
  for (const std::string& l : lines) all += l + "\n";
  return all;
}

}  // namespace kneectl::test
