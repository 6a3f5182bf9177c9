/* target_check.h -- `rths-target --check` and `--version` (target_check.c,
 * target_version.c); not a public API. */
#ifndef RTHS_TARGET_CHECK_H
#define RTHS_TARGET_CHECK_H

/* the readiness report (docs/target-pc.md "Readiness check"); argv as given to
 * rths-target (contains --check). Returns the exit code: 0 no FAIL, 1 a FAIL, 2 usage. */
int tgt_check_main(int argc, char **argv);

/* the version this binary was built from: `git describe` turned into a Debian
 * version (deploy/version.sh), e.g. "0.1.0~git101.948fc29" */
const char *tgt_version(void);

#endif /* RTHS_TARGET_CHECK_H */
