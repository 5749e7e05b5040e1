/* kneectl patient parameter block: a kneectl_params and a kneectl_options
 * (kneectl.h) as a versioned, CRC32-checked binary blob that firmware reads
 * from flash (docs/firmware.md section 6). C11 and C++ compatible; no heap,
 * no I/O.
 *
 * Format 2 (issue 24). Layout, all integers little-endian:
 *   offset  size  field
 *   0       4     magic           KNEECTL_PARAMS_BLOB_MAGIC ("KNPB" in memory order)
 *   4       2     format_version  KNEECTL_PARAMS_BLOB_FORMAT_VERSION (2)
 *   6       2     header_size     KNEECTL_PARAMS_BLOB_HEADER_SIZE
 *   8       4     api_version     KNEECTL_API_VERSION of the writer
 *   12      4     payload_size    KNEECTL_PARAMS_BLOB_PAYLOAD_SIZE of the writer
 *   16      4     payload_crc32   CRC-32 of the payload
 *   20      4     header_crc32    CRC-32 of bytes 0..19
 *   24      payload_size          payload: every field of kneectl_params, then
 *                                 every field of kneectl_options, in the order
 *                                 of the field lists (include/kneectl/kneectl_fields.hpp,
 *                                 struct_size left out), each as its C type's
 *                                 little-endian bytes (uint32_t and float 4,
 *                                 uint64_t 8; a float as its IEEE-754 bits),
 *                                 no padding: the same bytes on every machine.
 * CRC-32 is the IEEE 802.3 / zlib one (reflected, polynomial 0xEDB88320,
 * initial value and final xor 0xFFFFFFFF): "123456789" gives 0xCBF43926.
 *
 * The reader refuses, in this order: a blob shorter than the header, a wrong
 * magic, a header CRC that does not match, a format 1 block (FORMAT_V1: it
 * has no options; re-export it), another format_version or header_size,
 * another api_version, another payload_size, a blob shorter than header +
 * payload, a payload CRC that does not match, a block asking for the fatigue
 * estimator in a build without one (NO_ESTIMATOR), and finally params and
 * options that kneectl_validate_options() rejects. On any refusal *params and
 * *options are left untouched. */
#ifndef KNEECTL_PARAMS_BLOB_H
#define KNEECTL_PARAMS_BLOB_H

#include <stddef.h>
#include <stdint.h>

#include "kneectl/kneectl.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KNEECTL_PARAMS_BLOB_MAGIC 0x42504E4Bu /* bytes 'K' 'N' 'P' 'B' */
#define KNEECTL_PARAMS_BLOB_FORMAT_VERSION 2u
#define KNEECTL_PARAMS_BLOB_HEADER_SIZE 24u

typedef enum kneectl_blob_error {
  KNEECTL_BLOB_OK = 0,
  KNEECTL_BLOB_ERROR_NULL = 1,           /* a required pointer was NULL */
  KNEECTL_BLOB_ERROR_TRUNCATED = 2,      /* fewer bytes than the header, or than header + payload */
  KNEECTL_BLOB_ERROR_MAGIC = 3,          /* not a parameter block (e.g. erased flash) */
  KNEECTL_BLOB_ERROR_HEADER_CRC = 4,     /* header bytes corrupted */
  KNEECTL_BLOB_ERROR_FORMAT_VERSION = 5, /* format_version or header_size unknown to this reader */
  KNEECTL_BLOB_ERROR_API_VERSION = 6,    /* written for another KNEECTL_API_VERSION */
  KNEECTL_BLOB_ERROR_STRUCT_SIZE = 7,    /* payload_size is not this build's (another field list) */
  KNEECTL_BLOB_ERROR_PAYLOAD_CRC = 8,    /* payload bytes corrupted */
  KNEECTL_BLOB_ERROR_INVALID_PARAMS = 9, /* intact, but kneectl_validate_options() refuses it */
  KNEECTL_BLOB_ERROR_CAPACITY = 10,      /* writer: the output buffer is too small */
  KNEECTL_BLOB_ERROR_FORMAT_V1 = 11,     /* a format 1 block (API v3, no options): re-export it */
  KNEECTL_BLOB_ERROR_NO_ESTIMATOR = 12   /* fatigue_source estimator, and this build has none */
} kneectl_blob_error;

/* The payload: the fields of kneectl_params and kneectl_options but their
 * struct_size (neither struct has padding; params_blob.cpp asserts that this
 * is the field lists' sum). */
#define KNEECTL_PARAMS_BLOB_PAYLOAD_SIZE ((uint32_t)(sizeof(kneectl_params) + sizeof(kneectl_options) - 8u))
/* Bytes of a blob written by this build. */
#define KNEECTL_PARAMS_BLOB_SIZE (KNEECTL_PARAMS_BLOB_HEADER_SIZE + KNEECTL_PARAMS_BLOB_PAYLOAD_SIZE)

/* CRC-32 (see above) continued over len more bytes: start with crc = 0, feed
 * the result back in for the next piece. */
uint32_t kneectl_crc32(uint32_t crc, const void* data, size_t len);

/* Writes params and options (validated first, as kneectl_validate_options())
 * as a blob into out[0..capacity). On KNEECTL_BLOB_OK, *written (if not
 * NULL) = KNEECTL_PARAMS_BLOB_SIZE. Errors: NULL, CAPACITY, INVALID_PARAMS
 * (also for a wrong struct_size), NO_ESTIMATOR. */
kneectl_blob_error kneectl_params_blob_write(const kneectl_params* params, const kneectl_options* options,
                                             void* out, size_t capacity, size_t* written);

/* Reads a blob from blob[0..available) (available may exceed the blob, e.g.
 * a whole flash sector) into *params and *options (struct_size set), checking
 * everything listed above; then kneectl_init_with_options(ctrl, params,
 * options) runs what was exported. */
kneectl_blob_error kneectl_params_blob_read(const void* blob, size_t available, kneectl_params* params,
                                            kneectl_options* options);

/* A short stable name for an error code, e.g. "payload_crc". */
const char* kneectl_blob_error_name(kneectl_blob_error error);

#ifdef __cplusplus
}
#endif

#endif /* KNEECTL_PARAMS_BLOB_H */
