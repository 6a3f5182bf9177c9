/*
 * rths/link.h -- the LCM wire, target side: hand-checked decoders and chunk reassembly.
 *
 * The target never decodes an incoming message with lcm-gen's generated decode (it
 * mallocs per variable-length array).  These decoders read the LCM wire format
 * (8-byte big-endian fingerprint, then the fields in declaration order, big-endian)
 * directly from the receive buffer into caller-owned structs, check the fingerprint
 * against the generated type's hash, every length against its maximum
 * (firmware/msg/<type>.lcm constants) and that the message is consumed exactly.
 * Nothing here allocates, blocks or takes a lock; the reassembly buffer is owned by
 * the caller (the target's static 8 MiB buffer).
 *
 * Message types and channels: firmware/msg/<type>.lcm, docs/target-pc.md.
 */
#ifndef RTHS_LINK_H
#define RTHS_LINK_H

#include <stdint.h>
#include "rths/config_blob.h"
#include "rths/status.h"

/* ---- wire capacities (must equal the constants of firmware/msg/<type>.lcm) ------------ */
#define RTHS_LINK_CHUNK_MAX 32768u        /* config_chunk.MAX_DATA, bytes */
#define RTHS_LINK_MAX_CHUNKS 4096u        /* config_chunk.MAX_CHUNKS */
#define RTHS_LINK_GAINS_MAX 8u            /* gains.MAX_VALUES */
#define RTHS_LINK_TELEM_SAMPLES 64u       /* telemetry.MAX_SAMPLES */
#define RTHS_LINK_TELEM_CHANNELS 96u      /* telemetry.MAX_CHANNELS */
#define RTHS_LINK_MAC_BYTES 32u           /* auth_mac[32] (HMAC-SHA256, rths/link_auth.h) */
#define RTHS_LINK_MSG_MAX (RTHS_LINK_CHUNK_MAX + 256u) /* largest incoming message, bytes */

/* ---- channels ----------------------------------------------------------------- */
#define RTHS_CH_CONFIG "RTHS_CONFIG"         /* config_chunk  host -> target */
#define RTHS_CH_CONFIG_ACK "RTHS_CONFIG_ACK" /* chunk_ack     target -> host */
#define RTHS_CH_COMMAND "RTHS_COMMAND"       /* command       host -> target */
#define RTHS_CH_GAINS "RTHS_GAINS"           /* gains         host -> target */
#define RTHS_CH_ACK "RTHS_ACK"               /* ack           target -> host */
#define RTHS_CH_STATUS "RTHS_STATUS"         /* status        target -> host, 10 Hz */
#define RTHS_CH_TELEM "RTHS_TELEM"           /* telemetry     target -> host */
#define RTHS_CH_FAULT "RTHS_FAULT"           /* fault         target -> host */
#define RTHS_CH_CHANNELS "RTHS_CHANNELS"     /* channel_table target -> host, at ARM and 1 Hz */

/* command.cmd values beyond rths_cmd (1..8 are rths_cmd) */
#define RTHS_LINK_CMD_PING 100

/* ---- decoded messages (caller-owned) ------------------------------------------ */
typedef struct {
  int64_t request_id;
  int32_t upload_id;       /* != 0 */
  uint32_t index;          /* < count */
  uint32_t count;          /* [1, RTHS_LINK_MAX_CHUNKS] */
  uint32_t chunk_size;     /* [1, RTHS_LINK_CHUNK_MAX] */
  uint32_t total_len;      /* [1, RTHS_BLOB_MAX] */
  uint32_t blob_crc;       /* CRC-32 of the whole blob */
  uint32_t chunk_crc;      /* CRC-32 of data[0, n) */
  uint32_t n;              /* [1, RTHS_LINK_CHUNK_MAX] */
  const uint8_t *data;     /* points into the decoded buffer (valid while it is) */
  int32_t auth_key_id;     /* authentication tail, checked by rths/link_auth.h */
  int32_t auth_sender;
  int64_t auth_boot;
  int64_t auth_seq;
  uint8_t auth_mac[RTHS_LINK_MAC_BYTES];
} rths_link_chunk;

typedef struct {
  int64_t request_id;
  int32_t cmd;             /* rths_cmd or RTHS_LINK_CMD_PING; not range-checked here */
  int32_t auth_key_id;     /* authentication tail, checked by rths/link_auth.h */
  int32_t auth_sender;
  int64_t auth_boot;
  int64_t auth_seq;
  uint8_t auth_mac[RTHS_LINK_MAC_BYTES];
} rths_link_command;

typedef struct {
  int64_t request_id;
  int32_t kind;
  int32_t actuator;
  uint32_t n;                            /* [0, RTHS_LINK_GAINS_MAX] */
  double values[RTHS_LINK_GAINS_MAX];    /* finite */
  int32_t auth_key_id;     /* authentication tail, checked by rths/link_auth.h */
  int32_t auth_sender;
  int64_t auth_boot;
  int64_t auth_seq;
  uint8_t auth_mac[RTHS_LINK_MAC_BYTES];
} rths_link_gains;

/* Decoders.  buf/len: one LCM message payload as delivered to a subscriber.
 * RTHS_E_NULL, RTHS_E_LINK_DECODE (wrong fingerprint, truncated, trailing bytes,
 * a length outside [min, max]), RTHS_E_NONFINITE (gains).  On failure *out is
 * unspecified, nothing else changes. */
RTHS_MUST_CHECK rths_status rths_link_decode_chunk(const void *buf, uint32_t len, rths_link_chunk *out);
RTHS_MUST_CHECK rths_status rths_link_decode_command(const void *buf, uint32_t len, rths_link_command *out);
RTHS_MUST_CHECK rths_status rths_link_decode_gains(const void *buf, uint32_t len, rths_link_gains *out);

/* ---- chunk reassembly ---------------------------------------------------------
 * Chunk k covers [k*chunk_size, k*chunk_size + n); chunks may arrive in any order and
 * more than once.  A chunk with a new upload_id starts a new upload (a partial one is
 * discarded).  When the last missing chunk arrives the whole blob's CRC is checked:
 * on success `complete` is set; on mismatch the upload is discarded. */
typedef struct {
  uint8_t *buf;            /* caller-owned reassembly storage */
  uint32_t cap;            /* its size in bytes (<= RTHS_BLOB_MAX useful) */
  int32_t upload_id;       /* 0 = none */
  uint32_t count, chunk_size, total_len, blob_crc;
  uint32_t received;       /* distinct chunks held */
  uint32_t complete;       /* 1 once all chunks are in and the blob CRC matched */
  uint8_t have[RTHS_LINK_MAX_CHUNKS / 8u];
} rths_link_upload;

void rths_link_upload_init(rths_link_upload *u, uint8_t *buf, uint32_t cap);
/* Forget the current upload (keeps the storage). */
void rths_link_upload_reset(rths_link_upload *u);
/* Store one decoded chunk.  RTHS_OK: stored (or a duplicate of a stored chunk, which
 * is checked and ignored); *became_complete = 1 exactly once, when this chunk
 * completed the blob.  Errors change nothing, except RTHS_E_LINK_CHECKSUM from the
 * whole-blob check, which discards the upload:
 *   RTHS_E_RANGE          upload_id 0
 *   RTHS_E_CAPACITY       total_len > cap
 *   RTHS_E_SIZE           count/chunk_size/total_len inconsistent, or n wrong for index
 *   RTHS_E_LINK_SEQUENCE  index >= count, or header differs from this upload's
 *   RTHS_E_LINK_CHECKSUM  chunk CRC (chunk rejected) or blob CRC (upload discarded) */
RTHS_MUST_CHECK rths_status rths_link_upload_put(rths_link_upload *u, const rths_link_chunk *c,
                                                 int *became_complete);

#endif /* RTHS_LINK_H */
