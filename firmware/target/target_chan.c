/* target_chan.c -- channels with names on the bus: the channel_table message
 * (firmware/msg/channel_table.lcm) and the channel subset of the telemetry batches.
 *
 * The comm thread keeps the channel list of the active configuration
 * (rths_exec_telem_select): when the configuration changes it flushes the pending batch
 * (old layout), switches and publishes the table at once; it publishes it again at ARM
 * and every TGT_CHAN_PERIOD_NS.  Static storage only: no heap per message. */
#include <string.h>
#include <time.h>

#include "rths/link.h"
#include "rths/telem_select.h"
#include "rths_lcm_channel_table.h"
#include "target.h"

#define TGT_CHAN_PERIOD_NS 1000000000LL /* the table again every second */

static uint16_t g_idx[RTHS_TELEM_CHANNELS];
static int16_t g_idx16[RTHS_TELEM_CHANNELS];
static char *g_name[RTHS_TELEM_CHANNELS], *g_unit[RTHS_TELEM_CHANNELS], *g_desc[RTHS_TELEM_CHANNELS];
static uint32_t g_n, g_id;
static uint32_t g_cfg_valid, g_cfg_crc;          /* configuration the list belongs to */
static int64_t g_next;                           /* next periodic publication */
static uint64_t g_errors;
static uint8_t g_buf[32768];

_Static_assert(RTHS_TELEM_CHANNELS <= 96, "channel_table.MAX_CHANNELS");

static void active_cfg(const tgt *t, uint32_t *valid, uint32_t *crc) {
  const uint32_t a = atomic_load_explicit(&t->x->active, memory_order_acquire);
  *valid = t->x->slot[a & 1u].valid;
  *crc = *valid ? t->x->slot[a & 1u].crc : 0u;
}

static void rebuild(tgt *t) {
  active_cfg(t, &g_cfg_valid, &g_cfg_crc);
  g_n = rths_exec_telem_select(t->x, g_idx, RTHS_TELEM_CHANNELS);
  for (uint32_t k = 0; k < g_n; ++k) {
    g_idx16[k] = (int16_t)g_idx[k];
    g_name[k] = (char *)rths_telem_name(g_idx[k]);
    g_unit[k] = (char *)rths_telem_unit(g_idx[k]);
    g_desc[k] = (char *)rths_telem_desc(g_idx[k]);
  }
  g_id = rths_exec_telem_table_id(g_idx, g_n);
}

void tgt_chan_init(tgt *t) {
  rebuild(t);
  g_next = tgt_now_ns();
}

int tgt_chan_changed(const tgt *t) {
  uint32_t valid, crc;
  active_cfg(t, &valid, &crc);
  return valid != g_cfg_valid || crc != g_cfg_crc;
}

void tgt_chan_publish(tgt *t) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  rths_lcm_channel_table m = {
      .utime = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000,
      .table_id = (int32_t)g_id, .config_id = (int32_t)g_cfg_crc,
      .schema_version = (int32_t)RTHS_SCHEMA_VERSION, .n_table = (int16_t)RTHS_TELEM_CHANNELS,
      .n = (int16_t)g_n, .index = g_idx16, .name = g_name, .unit = g_unit, .description = g_desc};
  const int n = rths_lcm_channel_table_encode(g_buf, 0, (int)sizeof g_buf, &m);
  if (n < 0 || lcm_publish(t->lcm, RTHS_CH_CHANNELS, g_buf, (unsigned)n) != 0) g_errors++;
  g_next = tgt_now_ns() + TGT_CHAN_PERIOD_NS;
}

void tgt_chan_switch(tgt *t) {
  rebuild(t);
  tgt_chan_publish(t);
}

void tgt_chan_periodic(tgt *t, int64_t now) {
  if (now >= g_next) tgt_chan_publish(t);
}

uint32_t tgt_chan_pick(const double *full, double *row) {
  for (uint32_t k = 0; k < g_n; ++k) row[k] = full[g_idx[k]];
  return g_n;
}

uint32_t tgt_chan_count(void) { return g_n; }
uint32_t tgt_chan_id(void) { return g_id; }
uint64_t tgt_chan_errors(void) { return g_errors; }
