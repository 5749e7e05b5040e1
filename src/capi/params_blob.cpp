// The patient parameter block of include/kneectl/params_blob.h. Compiled into
// the C API library on the host and into the firmware (firmware/CMakeLists.txt).
// Header integers are encoded byte by byte (little-endian whatever the host);
// the payload is kneectl_params' object representation, which is only
// meaningful on a little-endian machine: a big-endian one refuses both ways.
#include "kneectl/params_blob.h"

#include <cstddef>
#include <cstdint>
#include <cstring>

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

bool little_endian() noexcept {
  const std::uint32_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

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
constexpr std::size_t off_magic = 0, off_format = 4, off_header_size = 6, off_api = 8, off_struct_size = 12,
                      off_payload_crc = 16, off_header_crc = 20;
constexpr std::size_t header_size = KNEECTL_PARAMS_BLOB_HEADER_SIZE;
static_assert(off_header_crc + 4 == header_size, "header layout");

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

kneectl_blob_error kneectl_params_blob_write(const kneectl_params* params, void* out, size_t capacity,
                                             size_t* written) {
  if (params == nullptr || out == nullptr) return KNEECTL_BLOB_ERROR_NULL;
  if (capacity < KNEECTL_PARAMS_BLOB_SIZE) return KNEECTL_BLOB_ERROR_CAPACITY;
  if (!little_endian() || kneectl_validate_params(params, nullptr, nullptr) != KNEECTL_OK)
    return KNEECTL_BLOB_ERROR_INVALID_PARAMS;
  auto* b = static_cast<unsigned char*>(out);
  unsigned char* payload = b + header_size;
  std::memcpy(payload, params, sizeof(kneectl_params));
  put_u32(b + off_magic, KNEECTL_PARAMS_BLOB_MAGIC);
  put_u16(b + off_format, KNEECTL_PARAMS_BLOB_FORMAT_VERSION);
  put_u16(b + off_header_size, header_size);
  put_u32(b + off_api, KNEECTL_API_VERSION);
  put_u32(b + off_struct_size, static_cast<std::uint32_t>(sizeof(kneectl_params)));
  put_u32(b + off_payload_crc, kneectl_crc32(0, payload, sizeof(kneectl_params)));
  put_u32(b + off_header_crc, kneectl_crc32(0, b, off_header_crc));
  if (written != nullptr) *written = KNEECTL_PARAMS_BLOB_SIZE;
  return KNEECTL_BLOB_OK;
}

kneectl_blob_error kneectl_params_blob_read(const void* blob, size_t available, kneectl_params* params) {
  if (blob == nullptr || params == nullptr) return KNEECTL_BLOB_ERROR_NULL;
  const auto* b = static_cast<const unsigned char*>(blob);
  if (available < header_size) return KNEECTL_BLOB_ERROR_TRUNCATED;
  if (get_u32(b + off_magic) != KNEECTL_PARAMS_BLOB_MAGIC) return KNEECTL_BLOB_ERROR_MAGIC;
  if (get_u32(b + off_header_crc) != kneectl_crc32(0, b, off_header_crc)) return KNEECTL_BLOB_ERROR_HEADER_CRC;
  if (get_u16(b + off_format) != KNEECTL_PARAMS_BLOB_FORMAT_VERSION || get_u16(b + off_header_size) != header_size)
    return KNEECTL_BLOB_ERROR_FORMAT_VERSION;
  if (get_u32(b + off_api) != KNEECTL_API_VERSION) return KNEECTL_BLOB_ERROR_API_VERSION;
  if (get_u32(b + off_struct_size) != sizeof(kneectl_params) || !little_endian())
    return KNEECTL_BLOB_ERROR_STRUCT_SIZE;
  if (available - header_size < sizeof(kneectl_params)) return KNEECTL_BLOB_ERROR_TRUNCATED;
  const unsigned char* payload = b + header_size;
  if (get_u32(b + off_payload_crc) != kneectl_crc32(0, payload, sizeof(kneectl_params)))
    return KNEECTL_BLOB_ERROR_PAYLOAD_CRC;
  kneectl_params p;
  std::memcpy(&p, payload, sizeof p);
  if (kneectl_validate_params(&p, nullptr, nullptr) != KNEECTL_OK) return KNEECTL_BLOB_ERROR_INVALID_PARAMS;
  *params = p;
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
  }
  return "unknown";
}

}  // extern "C"
