// The CSV of spec §7: one row per tick, in degrees, numbers in the shortest
// form that reads back to the same double (std::to_chars). Rows are built in
// a fixed buffer and written in large blocks; no iostream per field.
// Not real-time code (it does I/O), but write_row() does not allocate.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string_view>
#include <vector>

#include "kneectl/closed_loop.hpp"

namespace kneectl {

// The exact header line of spec §7 (without the newline); columns added later
// (status and fault, then fatigue_std) go last so the others keep their places.
inline constexpr std::string_view kCsvHeader =
    "t_s,ref_deg,theta_deg,error_deg,omega_deg_s,activation,fatigue,fatigue_estimate,u_fes,current_mA,"
    "tau_motor_Nm,tau_fes_Nm,tau_passive_Nm,tau_gravity_Nm,mode,stage,status,fault,fatigue_std";

// One row's values, as written. error_deg is computed from the degree values
// themselves, so error_deg == ref_deg − theta_deg holds in the written numbers.
struct CsvRow {
  double t_s;
  double ref_deg;
  double theta_deg;
  double error_deg;
  double omega_deg_s;
  double activation;
  double fatigue;
  double fatigue_estimate;
  double u_fes;
  double current_mA;
  double tau_motor_Nm;  // the command; 0 while FES drives
  double tau_fes_Nm;    // τ_ke of the torque breakdown
  double tau_passive_Nm;
  double tau_gravity_Nm;
  int mode;  // 1 motor, 2 FES
  std::uint64_t stage;
  std::uint32_t status;  // Command::status bits (docs/safety.md)
  int fault;             // 0, or the latched FaultCause code (docs/safety.md)
  double fatigue_std;    // σ of fatigue_estimate (estimator); NaN with the observer (issue 15)
};

[[nodiscard]] CsvRow make_csv_row(const TickRecord<double>& record) noexcept;

// Writes the header and rows to a stdio stream. The caller owns the stream.
class CsvWriter {
 public:
  explicit CsvWriter(std::FILE* out, std::size_t buffer_bytes = std::size_t{1} << 16);
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  ~CsvWriter();  // flushes what is buffered

  void write_header();
  void write_row(const CsvRow& row) noexcept;
  void write_row(const TickRecord<double>& record) noexcept { write_row(make_csv_row(record)); }

  // Writes out the buffer and fflush()es; false if any write so far failed.
  bool flush() noexcept;
  [[nodiscard]] bool ok() const noexcept { return ok_; }

 private:
  void drain() noexcept;
  void put(double value) noexcept;
  void put(std::uint64_t value) noexcept;
  void put(char c) noexcept { buffer_[used_++] = c; }

  std::FILE* out_;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  bool ok_ = true;
};

}  // namespace kneectl
