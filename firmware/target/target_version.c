/* target_version.c -- the version string of rths-target (`--version`, the --check
 * report). RTHS_VERSION comes from build/.../rths_version.h, written by deploy/deploy.mk
 * from `git describe` (deploy/version.sh); rebuilt when the version changes. */
#include "rths_version.h"
#include "target_check.h"

const char *tgt_version(void) { return RTHS_VERSION; }
