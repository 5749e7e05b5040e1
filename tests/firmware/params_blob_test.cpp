// The patient parameter block (include/kneectl/params_blob.h), host side.
//   params_blob_test                      unit checks (CRC-32 check value, round
//                                         trip, every corruption refused)
//   params_blob_test --check-export BLOB CONFIG
//                                         BLOB (knee_sim --export-params) reads
//                                         back to CONFIG's params, and writing
//                                         those again gives the same bytes
//   params_blob_test --make-bad KIND IN OUT
//                                         a refused variant of IN for the
//                                         firmware tests: KIND = payload_crc,
//                                         format_version, struct_size, api_version
// Exit 0 when every check holds, 1 otherwise, 2 on usage or I/O errors.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "config/config_loader.hpp"
#include "kneectl/kneectl.h"
#include "kneectl/params_blob.h"
#include "capi/params_export.hpp"

namespace {

int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("%s  %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++failures;
}

using Bytes = std::vector<unsigned char>;

bool read_file(const char* path, Bytes& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

bool write_file(const char* path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  return static_cast<bool>(out);
}

void put_u32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<unsigned char>(v >> (8 * i));
}
void put_u16(Bytes& b, std::size_t at, std::uint32_t v) {
  b[at] = static_cast<unsigned char>(v);
  b[at + 1] = static_cast<unsigned char>(v >> 8);
}
// Recomputes both CRCs, so that only the intended field is wrong.
void reseal(Bytes& b) {
  const std::size_t payload = b.size() - KNEECTL_PARAMS_BLOB_HEADER_SIZE;
  put_u32(b, 16, kneectl_crc32(0, b.data() + KNEECTL_PARAMS_BLOB_HEADER_SIZE, payload));
  put_u32(b, 20, kneectl_crc32(0, b.data(), 20));
}

Bytes blob_of(const kneectl_params& p) {
  Bytes b(KNEECTL_PARAMS_BLOB_SIZE);
  std::size_t n = 0;
  if (kneectl_params_blob_write(&p, b.data(), b.size(), &n) != KNEECTL_BLOB_OK) b.clear();
  return b;
}

kneectl_blob_error read(const Bytes& b, kneectl_params& p) { return kneectl_params_blob_read(b.data(), b.size(), &p); }

// The firmware tests' refused variants.
bool make_bad(const std::string& kind, Bytes& b) {
  if (b.size() != KNEECTL_PARAMS_BLOB_SIZE) return false;
  if (kind == "payload_crc") {
    b[KNEECTL_PARAMS_BLOB_HEADER_SIZE + 8] ^= 0x01u;  // one bit of a gain
  } else if (kind == "format_version") {
    put_u16(b, 4, KNEECTL_PARAMS_BLOB_FORMAT_VERSION + 1u);
    reseal(b);
  } else if (kind == "api_version") {
    put_u32(b, 8, KNEECTL_API_VERSION + 1u);
    reseal(b);
  } else if (kind == "struct_size") {
    // A writer whose kneectl_params was 4 bytes shorter: consistent in
    // itself (its payload, its CRCs), wrong for this firmware.
    b.erase(b.end() - 4, b.end());
    put_u32(b, 12, static_cast<std::uint32_t>(sizeof(kneectl_params) - 4));
    b[KNEECTL_PARAMS_BLOB_HEADER_SIZE] = static_cast<unsigned char>(sizeof(kneectl_params) - 4);
    reseal(b);
  } else {
    return false;
  }
  return true;
}

int unit_checks() {
  const char* digits = "123456789";
  check(kneectl_crc32(0, digits, 9) == 0xCBF43926u, "CRC-32 of \"123456789\" is 0xCBF43926");
  check(kneectl_crc32(kneectl_crc32(0, digits, 4), digits + 4, 5) == 0xCBF43926u, "CRC-32 continued over two pieces");
  check(kneectl_crc32(0, digits, 0) == 0u, "CRC-32 of nothing is 0");

  kneectl_params p;
  kneectl_default_params(&p);
  const Bytes b = blob_of(p);
  check(b.size() == KNEECTL_PARAMS_BLOB_SIZE, "default params write a blob of header + sizeof(kneectl_params)");
  kneectl_params q;
  std::memset(&q, 0xA5, sizeof q);
  check(read(b, q) == KNEECTL_BLOB_OK && std::memcmp(&p, &q, offsetof(kneectl_params, safety) + sizeof p.safety) == 0,
        "round trip: read gives the written params");
  check(blob_of(q) == b, "round trip: writing them again gives the same bytes");

  Bytes big = b;
  big.resize(4096, 0xFF);
  check(kneectl_params_blob_read(big.data(), big.size(), &q) == KNEECTL_BLOB_OK, "a blob in a larger (erased) sector reads");

  // Every single-bit corruption is refused, and *params stays untouched.
  int refused = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes c = b;
      c[i] ^= static_cast<unsigned char>(1u << bit);
      kneectl_params out;
      std::memset(&out, 0x5A, sizeof out);
      kneectl_params untouched;
      std::memset(&untouched, 0x5A, sizeof untouched);
      if (read(c, out) != KNEECTL_BLOB_OK && std::memcmp(&out, &untouched, sizeof out) == 0) ++refused;
    }
  }
  check(refused == static_cast<int>(b.size()) * 8,
        "every one of the " + std::to_string(b.size() * 8) + " single-bit corruptions is refused (" +
            std::to_string(refused) + ")");

  const struct {
    const char* kind;
    kneectl_blob_error expected;
  } bad[] = {{"payload_crc", KNEECTL_BLOB_ERROR_PAYLOAD_CRC},
             {"format_version", KNEECTL_BLOB_ERROR_FORMAT_VERSION},
             {"api_version", KNEECTL_BLOB_ERROR_API_VERSION},
             {"struct_size", KNEECTL_BLOB_ERROR_STRUCT_SIZE}};
  for (const auto& k : bad) {
    Bytes c = b;
    make_bad(k.kind, c);
    check(read(c, q) == k.expected, std::string("refused with ") + kneectl_blob_error_name(k.expected) + ": " + k.kind);
  }
  Bytes magic = b;
  magic[0] = 0xFF;
  check(read(magic, q) == KNEECTL_BLOB_ERROR_MAGIC, "erased flash / another magic: magic");
  Bytes header = b;
  header[13] ^= 0x10u;
  check(read(header, q) == KNEECTL_BLOB_ERROR_HEADER_CRC, "a corrupted header field: header_crc");
  check(kneectl_params_blob_read(b.data(), b.size() - 1, &q) == KNEECTL_BLOB_ERROR_TRUNCATED, "one byte short: truncated");
  check(kneectl_params_blob_read(b.data(), 10, &q) == KNEECTL_BLOB_ERROR_TRUNCATED, "shorter than the header: truncated");

  // Intact but invalid: CRCs right, a field out of range.
  kneectl_params invalid = p;
  Bytes iv = b;
  invalid.safety.max_current_mA = 500.0f;
  std::memcpy(iv.data() + KNEECTL_PARAMS_BLOB_HEADER_SIZE, &invalid, sizeof invalid);
  reseal(iv);
  check(read(iv, q) == KNEECTL_BLOB_ERROR_INVALID_PARAMS, "intact blob of invalid params: invalid_params");
  check(blob_of(invalid).empty(), "the writer refuses invalid params");
  Bytes small(KNEECTL_PARAMS_BLOB_SIZE - 1);
  check(kneectl_params_blob_write(&p, small.data(), small.size(), nullptr) == KNEECTL_BLOB_ERROR_CAPACITY,
        "the writer refuses a short buffer");
  check(kneectl_params_blob_read(nullptr, 10, &q) == KNEECTL_BLOB_ERROR_NULL, "NULL blob");
  return failures == 0 ? 0 : 1;
}

int check_export(const char* blob_path, const char* config_path) {
  Bytes b;
  if (!read_file(blob_path, b)) {
    std::fprintf(stderr, "params_blob_test: cannot read %s\n", blob_path);
    return 2;
  }
  kneectl_params expected;
  const kneectl::Scenario scenario = kneectl::load_scenario(config_path, {});
  if (const auto why = kneectl::to_c_params(scenario, expected)) {
    std::fprintf(stderr, "params_blob_test: %s\n", why->c_str());
    return 2;
  }
  kneectl_params got;
  const kneectl_blob_error e = read(b, got);
  check(e == KNEECTL_BLOB_OK, std::string(blob_path) + " reads: " + kneectl_blob_error_name(e));
  check(b.size() == KNEECTL_PARAMS_BLOB_SIZE, "file size is header + payload");
  check(std::memcmp(&got, &expected, sizeof got) == 0, "its params are the config's, every byte");
  check(blob_of(got) == b, "writing them again gives the file's bytes");
  kneectl_params defaults;
  kneectl_default_params(&defaults);
  const bool same = std::memcmp(&defaults, &got, offsetof(kneectl_params, safety) + sizeof got.safety) == 0;
  std::printf("info  %s params %s kneectl_default_params() bit for bit\n", config_path,
              same ? "equal" : "differ from");
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 1) return unit_checks();
    const std::string mode = argv[1];
    if (mode == "--check-export" && argc == 4) return check_export(argv[2], argv[3]);
    if (mode == "--make-bad" && argc == 5) {
      Bytes b;
      if (!read_file(argv[3], b) || !make_bad(argv[2], b) || !write_file(argv[4], b)) {
        std::fprintf(stderr, "params_blob_test: --make-bad %s %s %s failed\n", argv[2], argv[3], argv[4]);
        return 2;
      }
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "params_blob_test: %s\n", e.what());
    return 2;
  }
  std::fprintf(stderr, "usage: %s [--check-export BLOB CONFIG | --make-bad KIND IN OUT]\n", argv[0]);
  return 2;
}
