/*
 * rths/config_blob.h -- the one configuration format on the wire.
 *
 * The host compiles a test description (TOML) into this byte blob; the target receives
 * it in LCM chunks and the SIL runner reads the very same bytes.  Layout (all
 * little-endian):
 *
 *   offset 0   char[8]  magic "RTHSCFG\0"
 *          8   u32      schema version (RTHS_BLOB_VERSION = RTHS_SCHEMA_VERSION)
 *         12   u32      total length in bytes, header included
 *         16   u32      CRC-32 (IEEE 802.3) of bytes [24, total)
 *         20   u32      record count
 *         24   records: u16 tag, u16 reserved (0), u32 payload length, payload,
 *                       zero padding to a multiple of 8 bytes
 *
 * Payloads are arrays of little-endian doubles laid out as firmware/schema/records.toml
 * declares them (generated decoder: rths/cfg_gen.h).  The decoder never allocates: it checks every length
 * against the remaining bytes and the capacities of limits.h.
 */
#ifndef RTHS_CONFIG_BLOB_H
#define RTHS_CONFIG_BLOB_H

#include <stdint.h>
#include "rths/cfg_gen.h"
#include "rths/limits.h"
#include "rths/status.h"

#define RTHS_BLOB_MAGIC "RTHSCFG"
#define RTHS_BLOB_VERSION RTHS_SCHEMA_VERSION /* the schema version (rths/cfg_gen.h) */
#define RTHS_BLOB_HEADER 24u


/* RTHS_BLOB_MAX: limits.h */
/* padding record (any length): ignored by the firmware and the SIL runner */
#define RTHS_TAG_PAD 0xFFFFu

uint32_t rths_crc32(const uint8_t *p, uint32_t n);

/* Checks magic, version, declared length == len, CRC and that the records exactly
 * tile the blob.  RTHS_E_LINK_DECODE / RTHS_E_LINK_CHECKSUM. */
RTHS_MUST_CHECK rths_status rths_blob_check(const uint8_t *blob, uint32_t len);

/* Record iteration: *off starts at 0; returns 1 and fills tag/payload/plen, 0 at the end. */
int rths_blob_next(const uint8_t *blob, uint32_t len, uint32_t *off, uint16_t *tag,
                   const uint8_t **payload, uint32_t *plen);

#endif /* RTHS_CONFIG_BLOB_H */
