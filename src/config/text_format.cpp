#include "config/text_format.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace kneectl {

std::string shortest_text(double v) {
  std::array<char, 32> buf{};
  const std::to_chars_result r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

std::string number_text(double v) {
  std::array<char, 64> buf{};
  const bool whole = std::isfinite(v) && v == std::floor(v) && std::abs(v) < 1e15;
  const std::to_chars_result r = whole ? std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed)
                                       : std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

TextFile read_text_file(const std::string& path, std::size_t max_bytes, std::string_view kind,
                        std::string_view limit_name) {
  namespace fs = std::filesystem;
  TextFile out;
  const auto fail = [&out](std::string problem) {
    out.text.clear();
    out.problem = std::move(problem);
    return out;
  };
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return fail("cannot open: " + (ec ? ec.message() : std::string("no such file")));
  if (fs::is_directory(st)) return fail("is a directory; expected a " + std::string(kind));
  if (!fs::is_regular_file(st)) return fail("is not a regular file; expected a " + std::string(kind));
  const std::uintmax_t size = fs::file_size(path, ec);
  const std::string too_big =
      "is larger than the " + std::to_string(max_bytes) + "-byte limit for a " + std::string(limit_name);
  if (ec) return fail("cannot read its size: " + ec.message());
  if (size > max_bytes) return fail(too_big + " (" + std::to_string(size) + " bytes)");
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot open for reading");
  out.text.assign(max_bytes + 1, '\0');
  in.read(out.text.data(), static_cast<std::streamsize>(out.text.size()));
  if (in.bad()) return fail("cannot read");
  out.text.resize(static_cast<std::size_t>(in.gcount()));
  if (out.text.size() > max_bytes) return fail(too_big);
  return out;
}

}  // namespace kneectl
