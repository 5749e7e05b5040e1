// The patient parameter block of include/kneectl/params_blob.h. Compiled into
// the C API library on the host and into the firmware (firmware/CMakeLists.txt).
// Everything is encoded byte by byte, little-endian whatever the host: the
// header's integers, and the payload's fields, which come from the field
// lists of kneectl_fields.hpp (the ones the C API converts with), so a field
// added to kneectl_params or kneectl_options is carried with no edit here and
// changes payload_size (an old reader refuses the new block by its size).
#include "kneectl/params_blob.h"

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "kneectl/kneectl_fields.hpp"

namespace {

constexpr std::uint32_t crc_polynomial = 0xEDB88320u;  // reflected IEEE 802.3

// Four bits at a time: a 16-entry table (64 B of flash), built at compile time.
struct NibbleTable {
  std::uint32_t entry[16];
};
constexpr NibbleTable make_table() noexcept {
  NibbleTable t{};
  for (std::uint32_t n = 0; n < 16; ++n) {
    std::uint32_t c = n;
    for (int bit = 0; bit < 4; ++bit) c = (c & 1u) != 0 ? (c >> 1) ^ crc_polynomial : c >> 1;
    t.entry[n] = c;
  }
  return t;
}
constexpr NibbleTable table = make_table();

void put_u16(unsigned char* p, std::uint32_t v) noexcept {
  p[0] = static_cast<unsigned char>(v & 0xFFu);
  p[1] = static_cast<unsigned char>((v >> 8) & 0xFFu);
}
void put_u32(unsigned char* p, std::uint32_t v) noexcept {
  put_u16(p, v & 0xFFFFu);
  put_u16(p + 2, v >> 16);
}
std::uint32_t get_u16(const unsigned char* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8);
}
std::uint32_t get_u32(const unsigned char* p) noexcept { return get_u16(p) | (get_u16(p + 2) << 16); }

// Header field offsets (params_blob.h).
constexpr std::size_t off_magic = 0, off_format = 4, off_header_size = 6, off_api = 8, off_payload_size = 12,
                      off_payload_crc = 16, off_header_crc = 20;
constexpr std::size_t header_size = KNEECTL_PARAMS_BLOB_HEADER_SIZE;
static_assert(off_header_crc + 4 == header_size, "header layout");
constexpr std::uint32_t format_v1 = 1u;  // issue 14: a raw kneectl_params of API v3, no options

// The payload: kneectl_fields.hpp's lists in order, kneectl_params' then
// kneectl_options' (struct_size is in neither list), as a table of where each
// field sits in its struct and how wide it is. One loop walks it both ways
// (a few hundred bytes of flash, against about 3 KB for code per field).
struct FieldAt {
  std::uint16_t offset;  // in kneectl_params or kneectl_options
  std::uint8_t size;     // 4 (uint32_t, float) or 8 (uint64_t)
  std::uint8_t in_options;
};
template <typename T>
constexpr std::uint8_t width() noexcept {
  static_assert(std::is_same_v<T, float> || std::is_same_v<T, std::uint32_t> || std::is_same_v<T, std::uint64_t>,
                "the block carries float, uint32_t and uint64_t fields only");
  return static_cast<std::uint8_t>(sizeof(T));
}
#define KNEECTL_BLOB_PARAM(c, cpp) \
  {static_cast<std::uint16_t>(offsetof(kneectl_params, c)), width<decltype(kneectl_params{}.c)>(), 0},
#define KNEECTL_BLOB_SAFETY(type, name) \
  {static_cast<std::uint16_t>(offsetof(kneectl_params, safety.name)), width<type>(), 0},
#define KNEECTL_BLOB_OPTION(c, cpp) \
  {static_cast<std::uint16_t>(offsetof(kneectl_options, c)), width<decltype(kneectl_options{}.c)>(), 1},
#define KNEECTL_OPTION_X KNEECTL_BLOB_OPTION
constexpr FieldAt fields[] = {KNEECTL_PARAMS_FIELDS(KNEECTL_BLOB_PARAM) KNEECTL_SAFETY_PARAMS_FIELDS(
    KNEECTL_BLOB_SAFETY) KNEECTL_OPTIONS_FIELDS(KNEECTL_BLOB_OPTION)};
#undef KNEECTL_OPTION_X
#undef KNEECTL_BLOB_PARAM
#undef KNEECTL_BLOB_SAFETY
#undef KNEECTL_BLOB_OPTION
constexpr std::size_t payload_size_of() noexcept {
  std::size_t n = 0;
  for (const FieldAt& f : fields) n += f.size;
  return n;
}
constexpr std::size_t payload_size = payload_size_of();
static_assert(payload_size == KNEECTL_PARAMS_BLOB_PAYLOAD_SIZE,
              "KNEECTL_PARAMS_BLOB_PAYLOAD_SIZE is not the field lists' size (padding in kneectl_params/options?)");

// Field values as integers of their width (a float as its IEEE-754 bits),
// written little-endian whatever the host.
std::uint64_t load(const unsigned char* at, std::size_t size) noexcept {
  if (size == 8) {
    std::uint64_t v = 0;
    std::memcpy(&v, at, 8);
    return v;
  }
  std::uint32_t v = 0;
  std::memcpy(&v, at, 4);
  return v;
}
void store(unsigned char* at, std::size_t size, std::uint64_t v) noexcept {
  if (size == 8) {
    std::memcpy(at, &v, 8);
    return;
  }
  const auto v32 = static_cast<std::uint32_t>(v);
  std::memcpy(at, &v32, 4);
}

void encode(const kneectl_params& p, const kneectl_options& o, unsigned char* out) noexcept {
  for (const FieldAt& f : fields) {
    const auto* base = f.in_options != 0 ? reinterpret_cast<const unsigned char*>(&o)
                                         : reinterpret_cast<const unsigned char*>(&p);
    const std::uint64_t v = load(base + f.offset, f.size);
    for (std::size_t i = 0; i < f.size; ++i) *out++ = static_cast<unsigned char>((v >> (8u * i)) & 0xFFu);
  }
}
void decode(const unsigned char* in, kneectl_params& p, kneectl_options& o) noexcept {
  for (const FieldAt& f : fields) {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < f.size; ++i) v |= static_cast<std::uint64_t>(*in++) << (8u * i);
    auto* base = f.in_options != 0 ? reinterpret_cast<unsigned char*>(&o) : reinterpret_cast<unsigned char*>(&p);
    store(base + f.offset, f.size, v);
  }
}

// The estimator asked for in a build without one: its own code, before
// validation would call it invalid.
bool lacks_estimator(const kneectl_options& o) noexcept {
  return !kneectl::kHasFatigueEstimator && o.fatigue_source == KNEECTL_FATIGUE_SOURCE_ESTIMATOR;
}

}  // namespace

extern "C" {

uint32_t kneectl_crc32(uint32_t crc, const void* data, size_t len) {
  if (data == nullptr) return crc;
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < len; ++i) {
    crc ^= p[i];
    crc = (crc >> 4) ^ table.entry[crc & 0xFu];
    crc = (crc >> 4) ^ table.entry[crc & 0xFu];
  }
  return ~crc;
}

kneectl_blob_error kneectl_params_blob_write(const kneectl_params* params, const kneectl_options* options,
                                             void* out, size_t capacity, size_t* written) {
  if (params == nullptr || options == nullptr || out == nullptr) return KNEECTL_BLOB_ERROR_NULL;
  if (capacity < KNEECTL_PARAMS_BLOB_SIZE) return KNEECTL_BLOB_ERROR_CAPACITY;
  if (lacks_estimator(*options)) return KNEECTL_BLOB_ERROR_NO_ESTIMATOR;
  if (kneectl_validate_options(params, options, nullptr, nullptr) != KNEECTL_OK)
    return KNEECTL_BLOB_ERROR_INVALID_PARAMS;
  auto* b = static_cast<unsigned char*>(out);
  unsigned char* payload = b + header_size;
  encode(*params, *options, payload);
  put_u32(b + off_magic, KNEECTL_PARAMS_BLOB_MAGIC);
  put_u16(b + off_format, KNEECTL_PARAMS_BLOB_FORMAT_VERSION);
  put_u16(b + off_header_size, header_size);
  put_u32(b + off_api, KNEECTL_API_VERSION);
  put_u32(b + off_payload_size, static_cast<std::uint32_t>(payload_size));
  put_u32(b + off_payload_crc, kneectl_crc32(0, payload, payload_size));
  put_u32(b + off_header_crc, kneectl_crc32(0, b, off_header_crc));
  if (written != nullptr) *written = KNEECTL_PARAMS_BLOB_SIZE;
  return KNEECTL_BLOB_OK;
}

kneectl_blob_error kneectl_params_blob_read(const void* blob, size_t available, kneectl_params* params,
                                            kneectl_options* options) {
  if (blob == nullptr || params == nullptr || options == nullptr) return KNEECTL_BLOB_ERROR_NULL;
  const auto* b = static_cast<const unsigned char*>(blob);
  if (available < header_size) return KNEECTL_BLOB_ERROR_TRUNCATED;
  if (get_u32(b + off_magic) != KNEECTL_PARAMS_BLOB_MAGIC) return KNEECTL_BLOB_ERROR_MAGIC;
  if (get_u32(b + off_header_crc) != kneectl_crc32(0, b, off_header_crc)) return KNEECTL_BLOB_ERROR_HEADER_CRC;
  // A format 1 block is refused, not read with default options: its options
  // were the firmware's of its day, which an exporter can no longer vouch
  // for; re-exporting makes the block say what runs (docs/firmware.md).
  if (get_u16(b + off_format) == format_v1) return KNEECTL_BLOB_ERROR_FORMAT_V1;
  if (get_u16(b + off_format) != KNEECTL_PARAMS_BLOB_FORMAT_VERSION || get_u16(b + off_header_size) != header_size)
    return KNEECTL_BLOB_ERROR_FORMAT_VERSION;
  if (get_u32(b + off_api) != KNEECTL_API_VERSION) return KNEECTL_BLOB_ERROR_API_VERSION;
  if (get_u32(b + off_payload_size) != payload_size) return KNEECTL_BLOB_ERROR_STRUCT_SIZE;
  if (available - header_size < payload_size) return KNEECTL_BLOB_ERROR_TRUNCATED;
  const unsigned char* payload = b + header_size;
  if (get_u32(b + off_payload_crc) != kneectl_crc32(0, payload, payload_size)) return KNEECTL_BLOB_ERROR_PAYLOAD_CRC;
  kneectl_params p{};
  kneectl_options o{};
  decode(payload, p, o);
  p.struct_size = sizeof(kneectl_params);
  o.struct_size = sizeof(kneectl_options);
  if (lacks_estimator(o)) return KNEECTL_BLOB_ERROR_NO_ESTIMATOR;
  if (kneectl_validate_options(&p, &o, nullptr, nullptr) != KNEECTL_OK) return KNEECTL_BLOB_ERROR_INVALID_PARAMS;
  *params = p;
  *options = o;
  return KNEECTL_BLOB_OK;
}

const char* kneectl_blob_error_name(kneectl_blob_error error) {
  switch (error) {
    case KNEECTL_BLOB_OK: return "ok";
    case KNEECTL_BLOB_ERROR_NULL: return "null";
    case KNEECTL_BLOB_ERROR_TRUNCATED: return "truncated";
    case KNEECTL_BLOB_ERROR_MAGIC: return "magic";
    case KNEECTL_BLOB_ERROR_HEADER_CRC: return "header_crc";
    case KNEECTL_BLOB_ERROR_FORMAT_VERSION: return "format_version";
    case KNEECTL_BLOB_ERROR_API_VERSION: return "api_version";
    case KNEECTL_BLOB_ERROR_STRUCT_SIZE: return "struct_size";
    case KNEECTL_BLOB_ERROR_PAYLOAD_CRC: return "payload_crc";
    case KNEECTL_BLOB_ERROR_INVALID_PARAMS: return "invalid_params";
    case KNEECTL_BLOB_ERROR_CAPACITY: return "capacity";
    case KNEECTL_BLOB_ERROR_FORMAT_V1: return "format_v1";
    case KNEECTL_BLOB_ERROR_NO_ESTIMATOR: return "no_estimator";
  }
  return "unknown";
}

}  // extern "C"
