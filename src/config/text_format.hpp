// Text shared by the loader, the sweep, the metrics and the apps: the number
// forms they print and the bounded reading of an input file. Not real-time code.
#pragma once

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

}  // namespace kneectl
