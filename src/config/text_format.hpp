// Text shared by the loader, the sweep, the metrics and the apps: the number
// forms they print and the bounded reading of an input file. Not real-time code.
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <string_view>

namespace kneectl {

// The shortest text that reads back to the same double (std::to_chars):
// 0.01, not 0.010000; 1e+06 where that is shorter than 1000000.
[[nodiscard]] std::string shortest_text(double v);

// shortest_text, but whole numbers below 1e15 without an exponent (1000000,
// not 1e+06): how the loader shows numbers back in its messages.
[[nodiscard]] std::string number_text(double v);

// A whole file of at most max_bytes, read once (and at most one byte past
// the limit, in case it grew since it was checked). On failure `problem` is
// set, e.g. "cannot open: no such file" or "is larger than the 65536-byte
// limit for a sweep file"; `kind` names what was expected ("YAML file",
// "sweep file"), `limit_name` the file in the size message ("config file").
struct TextFile {
  std::string text;
  std::string problem;  // empty on success
};
[[nodiscard]] TextFile read_text_file(const std::string& path, std::size_t max_bytes, std::string_view kind,
                                      std::string_view limit_name);

// Walks a text line by line: `for (std::string_view row; lines.next(row);)`.
// Lines are numbered from 1 (line()); a trailing '\r' is dropped, and a final
// newline does not start another line.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}
  bool next(std::string_view& row) {
    if (at_ >= text_.size()) return false;
    const std::size_t end = std::min(text_.find('\n', at_), text_.size());
    row = text_.substr(at_, end - at_);
    at_ = end + 1;
    ++line_;
    if (!row.empty() && row.back() == '\r') row.remove_suffix(1);
    return true;
  }
  [[nodiscard]] std::size_t line() const { return line_; }

 private:
  std::string_view text_;
  std::size_t at_ = 0;
  std::size_t line_ = 0;
};

}  // namespace kneectl
