/* test_link_shm.c -- the shared-memory I/O backend: both sides map one region by
 * name, commands and measurements pass bit-exactly, `stale` reports a period without
 * a new measurement, and a region of another layout is refused. */
#include <string.h>
#include <unistd.h>
#include <stdio.h>
#include "testutil.h"
#include "rths/hal_shm.h"

static char name[64];

static int setup(void **st) {
  (void)st;
  snprintf(name, sizeof name, "/rths-test-shm-%d", (int)getpid());
  rths_shm_unlink(name);
  return 0;
}
static int teardown(void **st) {
  (void)st;
  rths_shm_unlink(name);
  return 0;
}

static void test_exchange(void **st) {
  (void)st;
  rths_shm_region *rt = NULL, *rp = NULL;
  assert_ok(rths_shm_map(name, &rt));   /* target creates */
  assert_ok(rths_shm_map(name, &rp));   /* peer maps the same object (second mapping) */
  assert_true(rt != rp);
  rths_hal_shm ht, hp;
  rths_hal hal;
  assert_ok(rths_hal_shm_attach(&ht, rt, &hal));
  assert_ok(rths_shm_peer_attach(&hp, rp));

  rths_hal_in in;
  assert_ok(hal.read(hal.ctx, &in));
  assert_int_equal(in.stale, 1); /* the peer has published nothing yet */

  rths_shm_meas m;
  memset(&m, 0, sizeof m);
  m.tick = 17;
  m.disp[0] = 1.25e-3;
  m.force[1] = -3.5e4;
  m.current[7] = 0.75;
  rths_shm_peer_write_meas(&hp, &m);
  assert_ok(hal.read(hal.ctx, &in));
  assert_int_equal(in.stale, 0);
  assert_int_equal(in.tick, 17);
  assert_true(in.disp[0] == 1.25e-3 && in.force[1] == -3.5e4 && in.current[7] == 0.75);
  assert_ok(hal.read(hal.ctx, &in)); /* nothing new: stale, previous values kept */
  assert_int_equal(in.stale, 1);
  assert_true(in.disp[0] == 1.25e-3);

  rths_hal_out out;
  memset(&out, 0, sizeof out);
  out.cmd_disp[3] = -2.0e-3;
  out.cmd_current[0] = 1.5;
  out.enable = 1;
  assert_ok(hal.write(hal.ctx, &out));
  assert_ok(hal.write(hal.ctx, &out));
  rths_shm_cmd c;
  assert_int_equal(rths_shm_peer_read_cmd(&hp, &c), 1);
  assert_int_equal(c.tick, 2); /* one per write */
  assert_true(c.cmd_disp[3] == -2.0e-3 && c.cmd_current[0] == 1.5 && c.enable == 1);
  rths_shm_unmap(rt);
  rths_shm_unmap(rp);
}

static void test_foreign_layout_refused(void **st) {
  (void)st;
  rths_shm_region *r = NULL;
  assert_ok(rths_shm_map(name, &r));
  r->version = RTHS_SHM_VERSION + 1u;
  rths_shm_region *r2 = NULL;
  assert_int_equal(rths_shm_map(name, &r2), RTHS_E_SIZE);
  assert_null(r2);
  rths_hal_shm h;
  rths_hal hal;
  assert_int_equal(rths_hal_shm_attach(&h, r, &hal), RTHS_E_SIZE);
  rths_shm_unmap(r);
  assert_int_equal(rths_shm_map("no-slash", &r2), RTHS_E_RANGE);
}

int main(void) {
  const struct CMUnitTest t[] = {
      cmocka_unit_test_setup_teardown(test_exchange, setup, teardown),
      cmocka_unit_test_setup_teardown(test_foreign_layout_refused, setup, teardown),
  };
  return cmocka_run_group_tests(t, NULL, NULL);
}
