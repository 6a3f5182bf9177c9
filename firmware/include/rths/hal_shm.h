/*
 * rths/hal_shm.h -- POSIX shared-memory I/O backend (reflective-memory style).
 *
 * One shared region (shm_open name, e.g. "/rths-io") holds two mailboxes, each
 * written by one side only and guarded by a sequence counter (seqlock: odd while
 * being written).  No locks; each side writes its own block every period and reads
 * the other's latest complete block.  The peer (rths-emu) uses the same layout and
 * the rths_shm_peer_* helpers below.
 *
 *   target  --cmd block  (rths_shm_cmd)  -->  emulator / lab I/O process
 *   target  <--meas block (rths_shm_meas) --  emulator / lab I/O process
 *
 * Mapping (shm_open + mmap, a system call at configuration time) is rths_shm_map(),
 * implemented outside the core (firmware/src/posix/shm_map.c, librthsposix) so the core
 * library stays free of system calls; rths_hal_shm_attach() (core) then works on the
 * mapped region.  The per-tick read/write are plain memory copies and atomics: they
 * never block.  read() reports stale = 1 when the peer has not
 * published a new measurement since the previous read (or a torn copy could not be
 * completed in RTHS_SHM_READ_TRIES attempts); the previous values are kept then.
 */
#ifndef RTHS_HAL_SHM_H
#define RTHS_HAL_SHM_H

#include <stdatomic.h>
#include <stdint.h>
#include "rths/hal.h"
#include "rths/limits.h"
#include "rths/status.h"

#define RTHS_SHM_MAGIC 0x31304d4853485452ull /* "RTHSHM01" little-endian */
#define RTHS_SHM_VERSION 1u
#define RTHS_SHM_READ_TRIES 4u              /* seqlock retries before giving up (stale) */

typedef struct {
  uint64_t tick;                     /* target's tick counter */
  double cmd_disp[RTHS_MAX_ACT];     /* m */
  double cmd_current[RTHS_MAX_ACT];  /* A */
  uint32_t enable;
  uint32_t pad;
} rths_shm_cmd;

typedef struct {
  uint64_t tick;                     /* peer's exchange counter */
  double disp[RTHS_MAX_ACT];         /* m */
  double force[RTHS_MAX_ACT];        /* N */
  double current[RTHS_MAX_ACT];      /* A */
  uint32_t interlock;                /* nonzero: E-stop / interlock input tripped (was padding:
                                        a peer that does not know it writes 0) */
  uint32_t pad;
} rths_shm_meas;

typedef struct {
  uint64_t magic;                    /* RTHS_SHM_MAGIC once initialised */
  uint32_t version;                  /* RTHS_SHM_VERSION */
  uint32_t size;                     /* sizeof(rths_shm_region) */
  uint32_t max_act;                  /* RTHS_MAX_ACT of the creator (must match) */
  uint32_t pad;
  _Alignas(64) _Atomic uint64_t cmd_seq;   /* target writes */
  rths_shm_cmd cmd;
  _Alignas(64) _Atomic uint64_t meas_seq;  /* peer writes */
  rths_shm_meas meas;
} rths_shm_region;

typedef struct {
  rths_shm_region *r;
  uint64_t last_meas_seq;
  rths_shm_meas last;                /* latest complete measurement */
  uint64_t stale_reads;              /* reads that found nothing new */
} rths_hal_shm;

/* ---- core (no system calls) ---- */
/* Initialise the header of a zero-filled region (the first side to map it does this;
 * idempotent), then check it.  RTHS_E_NULL, RTHS_E_SIZE (another layout:
 * magic/version/size/max_act differ). */
RTHS_MUST_CHECK rths_status rths_shm_region_check(rths_shm_region *r);
/* Target side: use the mapped region r and fill *hal with this backend. */
RTHS_MUST_CHECK rths_status rths_hal_shm_attach(rths_hal_shm *h, rths_shm_region *r, rths_hal *hal);
/* Peer side (emulator): attach, write measurements, read commands. */
RTHS_MUST_CHECK rths_status rths_shm_peer_attach(rths_hal_shm *h, rths_shm_region *r);
void rths_shm_peer_write_meas(rths_hal_shm *h, const rths_shm_meas *m);
/* 1 when a complete command block was copied (new or not), 0 when torn */
int rths_shm_peer_read_cmd(rths_hal_shm *h, rths_shm_cmd *c);

/* ---- mapping (librthsposix, firmware/src/posix/shm_map.c: system calls, configuration time) ---- */
/* Map (create and size if absent) the region `name` ("/name", <= 250 chars).
 * RTHS_E_RANGE (bad name), RTHS_E_HAL (shm_open/ftruncate/mmap failed),
 * RTHS_E_SIZE (existing region of another size or layout). */
RTHS_MUST_CHECK rths_status rths_shm_map(const char *name, rths_shm_region **r);
void rths_shm_unmap(rths_shm_region *r);
/* Remove the name (existing mappings stay valid). */
void rths_shm_unlink(const char *name);

#endif /* RTHS_HAL_SHM_H */
