// The CSV of spec §7: one row per tick, in degrees, numbers in the shortest
// form that reads back to the same double (std::to_chars). Rows are built in
// a fixed buffer and written in large blocks; no iostream per field.
// Not real-time code (it does I/O), but write_row() does not allocate.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string_view>
#include <type_traits>
#include <vector>

#include "kneectl/closed_loop.hpp"

namespace kneectl {

// The CSV's columns (spec §7), in order, one line each: X(name with its unit,
// C++ type, value), each ending in a backslash, so a new column is one added
// line (last, above the closing comment). This list is the only place the
// columns are written out:
// kCsvHeader, CsvRow, make_csv_row(), CsvWriter::write_row() and the Python
// module's arrays are all expanded from it. Doubles are written in the
// shortest form that reads back to the same double, whole numbers as
// integers. Columns added later (status and fault, then fatigue_std) go last
// so the others keep their places. In a value, `r` is the TickRecord, `c` its
// command, `row` the row being filled (its earlier columns are set), and
// kRadPerDeg = π/180: error_deg is computed from the degree values themselves,
// so error_deg == ref_deg − theta_deg holds in the written numbers.
#define KNEECTL_CSV_COLUMNS(X)                                                      \
  X(t_s, double, r.t_s)                                                             \
  X(ref_deg, double, c.reference_rad / kRadPerDeg)                                  \
  X(theta_deg, double, r.state[state_index::theta] / kRadPerDeg)                    \
  X(error_deg, double, row.ref_deg - row.theta_deg)                                 \
  X(omega_deg_s, double, r.state[state_index::omega] / kRadPerDeg)                  \
  X(activation, double, r.state[state_index::activation])                           \
  X(fatigue, double, fatigue_of(r.state))                                           \
  X(fatigue_estimate, double, c.fatigue_estimate)                                   \
  X(u_fes, double, c.u_fes)                                                         \
  X(current_mA, double, c.current_mA)                                               \
  X(tau_motor_Nm, double, c.motor_torque_Nm) /* the command; 0 while FES drives */  \
  X(tau_fes_Nm, double, r.torques.fes_Nm) /* τ_ke of the torque breakdown */        \
  X(tau_passive_Nm, double, r.torques.passive_Nm)                                   \
  X(tau_gravity_Nm, double, r.torques.gravity_Nm)                                   \
  X(mode, int, static_cast<int>(c.mode)) /* 1 motor, 2 FES */                       \
  X(stage, std::uint64_t, c.stage)                                                  \
  X(status, std::uint32_t, c.status) /* Command::status bits (docs/safety.md) */    \
  X(fault, int, static_cast<int>(c.fault)) /* 0, or the latched FaultCause code */  \
  X(fatigue_std, double, c.fatigue_std) /* σ of fatigue_estimate; NaN with the observer */ \
  X(disturbance_estimate_Nm, double, c.disturbance_estimate_Nm) /* d̂; NaN without the disturbance state */ \
  /* a new column is one line above this one */

#define KNEECTL_CSV_HEADER_CELL(name, type, value) "," #name
#define KNEECTL_CSV_COUNT_ONE(name, type, value) +1
#define KNEECTL_CSV_MEMBER(name, type, value) type name;

// The exact header line of spec §7 (without the newline).
inline constexpr std::string_view kCsvHeader =
    std::string_view(KNEECTL_CSV_COLUMNS(KNEECTL_CSV_HEADER_CELL)).substr(1);
inline constexpr std::size_t kCsvColumnCount = 0 KNEECTL_CSV_COLUMNS(KNEECTL_CSV_COUNT_ONE);

// One row's values, as written.
struct CsvRow {
  KNEECTL_CSV_COLUMNS(KNEECTL_CSV_MEMBER)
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
  // One cell: a double in shortest form, a whole number (mode, stage,
  // status, fault) as its decimal digits.
  void put_cell(double value) noexcept { put(value); }
  template <typename Int>
    requires std::is_integral_v<Int>
  void put_cell(Int value) noexcept {
    put(static_cast<std::uint64_t>(value));
  }

  std::FILE* out_;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  bool ok_ = true;
};

}  // namespace kneectl
