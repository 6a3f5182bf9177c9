/* test_schema_walk.c -- the schema corpus: every field of every record at and beyond its
 * bounds (host/rths/schema_walk.py writes the cases with the generated Python
 * validator's verdicts, tests/scripts/schema_walk.py the file; the build makes it).
 * rths_cfg_decode must give each case's code and name its field and record index; every
 * blob sits in an exact-size heap block, so the sanitizer build sees any over-read.
 * Rejected cases also go through rths_exec_stage_blob: the same code, nothing staged. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "rths/cfg_gen.h"
#include "rths/exec.h"

#ifndef SCHEMA_WALK_FILE
#define SCHEMA_WALK_FILE "schema_walk.bin"
#endif

static rths_cfg C;
static rths_exec X;

static uint32_t rd32(const uint8_t *p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint8_t *slurp(const char *path, size_t *n) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  const long sz = ftell(f);
  fseek(f, 0, SEEK_SET);
  uint8_t *b = malloc((size_t)sz);
  if (b && fread(b, 1, (size_t)sz, f) != (size_t)sz) {
    free(b);
    b = NULL;
  }
  fclose(f);
  *n = (size_t)sz;
  return b;
}

static void test_walk(void **st) {
  (void)st;
  const char *path = getenv("RTHS_SCHEMA_WALK");
  if (!path) path = SCHEMA_WALK_FILE;
  size_t size = 0;
  uint8_t *file = slurp(path, &size);
  if (!file) {
    print_error("schema walk file %s missing (the build writes it: make tests)\n", path);
    fail();
  }
  assert_ok(rths_exec_init(&X));
  const uint32_t n = rd32(file);
  size_t off = 4;
  uint32_t rejected = 0, staged_rejects = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t blen = rd32(file + off);
    off += 4;
    uint8_t *blob = malloc(blen);
    memcpy(blob, file + off, blen);
    off += blen;
    int32_t want, index;
    memcpy(&want, file + off, 4);
    memcpy(&index, file + off + 4, 4);
    off += 8;
    const uint16_t kl = (uint16_t)(file[off] | (file[off + 1] << 8));
    char key[256] = {0};
    memcpy(key, file + off + 2, kl < 255 ? kl : 255);
    off += 2u + kl;
    const uint16_t nl = (uint16_t)(file[off] | (file[off + 1] << 8));
    char name[256] = {0};
    memcpy(name, file + off + 2, nl < 255 ? nl : 255);
    off += 2u + nl;
    const rths_status got = rths_cfg_decode(&C, blob, blen, RTHS_CFG_FIRMWARE | RTHS_CFG_EMULATOR);
    if ((int32_t)got != want) {
      print_error("case %s: code %d, want %d (%s)\n", name, (int)got, (int)want,
                  rths_cfg_why(&C) ? rths_cfg_why(&C) : "");
      fail();
    }
    if (want != 0) {
      rejected++;
      if (!C.err.def || strcmp(C.err.def->key, key) != 0 || C.err.index != index) {
        print_error("case %s: names %s[%d], want %s[%d]\n", name, C.err.def ? C.err.def->key : "(none)",
                    (int)C.err.index, key, (int)index);
        fail();
      }
      /* the firmware path: when the error is in a firmware record (a firmware-scope decode
       * rejects it too), staging rejects it with the same code and stages nothing */
      const rths_status fw = rths_cfg_decode(&C, blob, blen, RTHS_CFG_FIRMWARE);
      if (fw != RTHS_OK) {
        const rths_status s2 = rths_exec_stage_blob(&X, blob, blen);
        if ((int32_t)s2 != want) {
          print_error("case %s: staging code %d, want %d\n", name, (int)s2, (int)want);
          fail();
        }
        staged_rejects++;
      }
    }
    free(blob);
  }
  free(file);
  print_message("# schema walk: %u cases, %u rejected (%u through staging)\n", n, rejected, staged_rejects);
  assert_true(n > 2000);
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_walk)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
