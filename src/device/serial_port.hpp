// The byte link to a device (docs/stimulator.md): a small interface so the
// driver runs the same over a USB serial port and, in the tests, a pty. POSIX
// only. A later motor drive (CiA 402 over SocketCAN) or an angle sensor gets
// its own link behind its own device interface; this one carries bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace kneectl {

class ByteLink {
 public:
  virtual ~ByteLink() = default;
  // Writes every byte (bounded wait); false on an error or a timeout.
  virtual bool write_all(std::span<const std::uint8_t> bytes) = 0;
  // Reads what is there, waiting at most timeout_ms for the first byte:
  // the count read, 0 when none came, -1 on an error (the link is gone).
  virtual long read_some(std::span<std::uint8_t> buffer, int timeout_ms) = 0;
};

// A serial port (or pty) in raw mode, 8N1, no flow control, at `baud`.
class SerialPort final : public ByteLink {
 public:
  // Opens `path`; on failure returns nullptr and sets `error`.
  static std::unique_ptr<SerialPort> open(const std::string& path, unsigned baud, std::string& error);
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  bool write_all(std::span<const std::uint8_t> bytes) override;
  long read_some(std::span<std::uint8_t> buffer, int timeout_ms) override;

 private:
  explicit SerialPort(int fd) : fd_(fd) {}
  int fd_;
};

// The ScienceMode4 devices' rate (RehaMove3 / P24 over USB serial).
inline constexpr unsigned kScienceMode4Baud = 460800;

}  // namespace kneectl
