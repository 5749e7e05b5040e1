#include "sim/csv_writer.hpp"

#include <algorithm>
#include <charconv>
#include <numbers>

namespace kneectl {

namespace {
// Degrees are rad / (π/180), the inverse of the loader's · (π/180). The
// round trip is not always exact: a configured 60° prints as
// 59.99999999999999 (one ulp), since the CSV writes shortest round-trip digits.
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// Longest field: a double in shortest form is at most 24 characters
// ("-2.2250738585072014e-308"), a whole number at most 20; every field
// with its comma fits easily.
constexpr std::size_t kMaxRowBytes = kCsvColumnCount * 32;
}  // namespace

CsvRow make_csv_row(const TickRecord<double>& record) noexcept {
  const TickRecord<double>& r = record;
  const Command<double>& c = record.command;
  CsvRow row{};
#define KNEECTL_CSV_FILL(name, type, value) row.name = value;
  KNEECTL_CSV_COLUMNS(KNEECTL_CSV_FILL)
#undef KNEECTL_CSV_FILL
  return row;
}

CsvWriter::CsvWriter(std::FILE* out, std::size_t buffer_bytes)
    : out_(out), buffer_(std::max(buffer_bytes, 2 * kMaxRowBytes)) {}

CsvWriter::~CsvWriter() { flush(); }

void CsvWriter::drain() noexcept {
  if (used_ == 0) return;
  if (ok_ && std::fwrite(buffer_.data(), 1, used_, out_) != used_) ok_ = false;
  used_ = 0;
}

bool CsvWriter::flush() noexcept {
  drain();
  if (std::fflush(out_) != 0) ok_ = false;
  return ok_;
}

void CsvWriter::put(double value) noexcept {
  char* const first = buffer_.data() + used_;
  const std::to_chars_result r = std::to_chars(first, buffer_.data() + buffer_.size(), value);
  used_ = static_cast<std::size_t>(r.ptr - buffer_.data());
}

void CsvWriter::put(std::uint64_t value) noexcept {
  char* const first = buffer_.data() + used_;
  const std::to_chars_result r = std::to_chars(first, buffer_.data() + buffer_.size(), value);
  used_ = static_cast<std::size_t>(r.ptr - buffer_.data());
}

void CsvWriter::write_header() {
  if (buffer_.size() - used_ < kCsvHeader.size() + 1) drain();
  std::copy(kCsvHeader.begin(), kCsvHeader.end(), buffer_.begin() + static_cast<std::ptrdiff_t>(used_));
  used_ += kCsvHeader.size();
  put('\n');
}

void CsvWriter::write_row(const CsvRow& row) noexcept {
  if (buffer_.size() - used_ < kMaxRowBytes) drain();
  // Every cell and its comma; the last comma becomes the newline.
#define KNEECTL_CSV_PUT(name, type, value) \
  put_cell(row.name);                      \
  put(',');
  KNEECTL_CSV_COLUMNS(KNEECTL_CSV_PUT)
#undef KNEECTL_CSV_PUT
  buffer_[used_ - 1] = '\n';
}

}  // namespace kneectl
