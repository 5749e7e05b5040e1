/* kneectl patient parameter block: a kneectl_params (kneectl.h) as a
 * versioned, CRC32-checked binary blob that firmware reads from flash
 * (docs/firmware.md). C11 and C++ compatible; no heap, no I/O.
 *
 * Layout, all integers little-endian:
 *   offset  size  field
 *   0       4     magic           KNEECTL_PARAMS_BLOB_MAGIC ("KNPB" in memory order)
 *   4       2     format_version  KNEECTL_PARAMS_BLOB_FORMAT_VERSION
 *   6       2     header_size     KNEECTL_PARAMS_BLOB_HEADER_SIZE
 *   8       4     api_version     KNEECTL_API_VERSION of the writer
 *   12      4     struct_size     sizeof(kneectl_params) of the writer = payload bytes
 *   16      4     payload_crc32   CRC-32 of the payload
 *   20      4     header_crc32    CRC-32 of bytes 0..19
 *   24      struct_size           payload: the kneectl_params object as stored
 *                                 in memory (little-endian, natural alignment;
 *                                 the same bytes on x86-64 and Arm EABI,
 *                                 kneectl_c.cpp asserts the layout)
 * CRC-32 is the IEEE 802.3 / zlib one (reflected, polynomial 0xEDB88320,
 * initial value and final xor 0xFFFFFFFF): "123456789" gives 0xCBF43926.
 *
 * The reader refuses, in this order: a blob shorter than the header, a wrong
 * magic, a header CRC that does not match, another format_version or
 * header_size, another api_version, a struct_size other than this build's
 * sizeof(kneectl_params), a blob shorter than header + payload, a payload CRC
 * that does not match, and finally params that kneectl_validate_params()
 * rejects. On any refusal *params is left untouched. */
#ifndef KNEECTL_PARAMS_BLOB_H
#define KNEECTL_PARAMS_BLOB_H

#include <stddef.h>
#include <stdint.h>

#include "kneectl/kneectl.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KNEECTL_PARAMS_BLOB_MAGIC 0x42504E4Bu /* bytes 'K' 'N' 'P' 'B' */
#define KNEECTL_PARAMS_BLOB_FORMAT_VERSION 1u
#define KNEECTL_PARAMS_BLOB_HEADER_SIZE 24u

typedef enum kneectl_blob_error {
  KNEECTL_BLOB_OK = 0,
  KNEECTL_BLOB_ERROR_NULL = 1,           /* a required pointer was NULL */
  KNEECTL_BLOB_ERROR_TRUNCATED = 2,      /* fewer bytes than the header, or than header + payload */
  KNEECTL_BLOB_ERROR_MAGIC = 3,          /* not a parameter block (e.g. erased flash) */
  KNEECTL_BLOB_ERROR_HEADER_CRC = 4,     /* header bytes corrupted */
  KNEECTL_BLOB_ERROR_FORMAT_VERSION = 5, /* format_version or header_size unknown to this reader */
  KNEECTL_BLOB_ERROR_API_VERSION = 6,    /* written for another KNEECTL_API_VERSION */
  KNEECTL_BLOB_ERROR_STRUCT_SIZE = 7,    /* written for another sizeof(kneectl_params) */
  KNEECTL_BLOB_ERROR_PAYLOAD_CRC = 8,    /* payload bytes corrupted */
  KNEECTL_BLOB_ERROR_INVALID_PARAMS = 9, /* intact, but kneectl_validate_params() refuses it */
  KNEECTL_BLOB_ERROR_CAPACITY = 10       /* writer: the output buffer is too small */
} kneectl_blob_error;

/* Bytes of a blob written by this build: header + sizeof(kneectl_params). */
#define KNEECTL_PARAMS_BLOB_SIZE (KNEECTL_PARAMS_BLOB_HEADER_SIZE + (uint32_t)sizeof(kneectl_params))

/* CRC-32 (see above) continued over len more bytes: start with crc = 0, feed
 * the result back in for the next piece. */
uint32_t kneectl_crc32(uint32_t crc, const void* data, size_t len);

/* Writes params (validated first) as a blob into out[0..capacity). On
 * KNEECTL_BLOB_OK, *written (if not NULL) = KNEECTL_PARAMS_BLOB_SIZE.
 * Errors: NULL, CAPACITY, INVALID_PARAMS (also for a wrong struct_size). */
kneectl_blob_error kneectl_params_blob_write(const kneectl_params* params, void* out, size_t capacity,
                                             size_t* written);

/* Reads a blob from blob[0..available) (available may exceed the blob, e.g.
 * a whole flash sector) into *params, checking everything listed above. */
kneectl_blob_error kneectl_params_blob_read(const void* blob, size_t available, kneectl_params* params);

/* A short stable name for an error code, e.g. "payload_crc". */
const char* kneectl_blob_error_name(kneectl_blob_error error);

#ifdef __cplusplus
}
#endif

#endif /* KNEECTL_PARAMS_BLOB_H */
