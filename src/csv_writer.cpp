#include "csv_writer.hpp"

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
// ("-2.2250738585072014e-308"); 19 fields plus commas and newline fit easily.
constexpr std::size_t kMaxRowBytes = 19 * 32;
}  // namespace

CsvRow make_csv_row(const TickRecord<double>& record) noexcept {
  const Command<double>& c = record.command;
  CsvRow row{};
  row.t_s = record.t_s;
  row.ref_deg = c.reference_rad / kRadPerDeg;
  row.theta_deg = record.state[state_index::theta] / kRadPerDeg;
  row.error_deg = row.ref_deg - row.theta_deg;
  row.omega_deg_s = record.state[state_index::omega] / kRadPerDeg;
  row.activation = record.state[state_index::activation];
  row.fatigue = fatigue_of(record.state);
  row.fatigue_estimate = c.fatigue_estimate;
  row.u_fes = c.u_fes;
  row.current_mA = c.current_mA;
  row.tau_motor_Nm = c.motor_torque_Nm;
  row.tau_fes_Nm = record.torques.fes_Nm;
  row.tau_passive_Nm = record.torques.passive_Nm;
  row.tau_gravity_Nm = record.torques.gravity_Nm;
  row.mode = static_cast<int>(c.mode);
  row.stage = c.stage;
  row.status = c.status;
  row.fault = static_cast<int>(c.fault);
  row.fatigue_std = c.fatigue_std;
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
  const double fields[] = {row.t_s,        row.ref_deg,          row.theta_deg,      row.error_deg,
                           row.omega_deg_s, row.activation,      row.fatigue,        row.fatigue_estimate,
                           row.u_fes,      row.current_mA,       row.tau_motor_Nm,   row.tau_fes_Nm,
                           row.tau_passive_Nm, row.tau_gravity_Nm};
  for (const double f : fields) {
    put(f);
    put(',');
  }
  put(static_cast<std::uint64_t>(row.mode));
  put(',');
  put(row.stage);
  put(',');
  put(static_cast<std::uint64_t>(row.status));
  put(',');
  put(static_cast<std::uint64_t>(row.fault));
  put(',');
  put(row.fatigue_std);
  put('\n');
}

}  // namespace kneectl
