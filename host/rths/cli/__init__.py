"""The `rths` command line: one module per command group, registered by `main`.

Run subcommands (each has --help):
  rths compile TEST.toml OUT.blob   validate a test description, write the configuration blob
  rths sil TEST.toml [-o RUN.h5]    lockstep SIL run (firmware tick + emulator), run file
  rths run TEST.toml [-o RUN.h5]    the whole real-time run on rths-target: check, upload,
                                    load, arm, start, gather (progress on stderr), report
  rths upload|load|arm|start|stop|hold|abort|reset|disarm|status|record
                                    single steps against a running target

Exit codes (every subcommand): 0 ok; 1 rejected or failed (an unstable test without
--run-unstable, a command the target refused, a run that did not end DONE with every
sample, an internal error); 2 usage error or invalid input (test file, key file, an
existing output file without --overwrite); 3 target timeout (no heartbeat / no answer);
4 unstable (rths check); 5 disk full or write error: the run file was not finished, the
samples written so far are kept in the spool it names (rths.runfile.read_spool).

Analysis subcommands (each has --help):
  rths gm FILE        read a PEER .AT2 record; scale, resample, export CSV
  rths check          stability of the SDOF RTHS loop (poles, margin, critical delay);
                      rths check TEST.toml: the whole configured loop (MDOF)
  rths characterize TEST.toml
                      open-loop characterization of the actuator, then tune a compensator
  rths damper-id      identify a Maxwell damper (K_D, C_D, alpha) by PSO; KV equivalents
  rths report RUN.h5  report of a run file (PNG + self-contained HTML, --pdf)

Control room (docs/user-guide.md):
  rths monitor        live web page of the target: viewers, one operator (HOLD/ABORT)
  rths spy            lcm-spy with the RTHS message types
  rths replay LOG     replay an lcm-logger log without ever re-arming a target

Modules: analysis (gm, check, damper-id, report), characterize (characterize, the MDOF
check), sim (compile, sil), run (run),
target (upload ... record), keys (key), sweep (sweep); common holds the shared options
and exit codes.  Every command imports what it needs when it runs, so `rths --version`
and `rths --help` import neither numpy, scipy nor matplotlib.

A top-level handler turns every error into a message on stderr and an exit code: no
Python traceback reaches the user (`rths --debug COMMAND ...` prints it).
"""
from __future__ import annotations

import argparse
import sys

from .. import __version__
from . import analysis, characterize, keys, opensees, run, sim, sweep, target
from ..monitor import cli as control_room  # rths monitor, spy, replay
from .common import EXIT_DISK, EXIT_FAIL, EXIT_USAGE, link_exit

GROUPS = (analysis, characterize, keys, sweep, sim, run, target, opensees, control_room)  # order of the help listing


def build_parser():
    p = argparse.ArgumentParser(prog="rths", description="RTHS controller host tools",
                                epilog="exit codes: 0 ok, 1 rejected/failed, 2 usage or invalid input "
                                       "(test, key or output file), 3 target timeout, 4 unstable "
                                       "(rths check), 5 disk full or write error (run data kept)")
    p.add_argument("--version", action="version", version=f"rths {__version__}")
    p.add_argument("--debug", action="store_true",
                   help="print the Python traceback of an error (for a bug report)")
    sub = p.add_subparsers(dest="cmd", metavar="COMMAND")
    for g in GROUPS:
        g.register(sub)
    return p


def main(argv=None):
    p = build_parser()
    a = p.parse_args(argv)
    if getattr(a, "func", None) is None:
        p.print_help()
        return 0
    try:
        return a.func(a)
    except KeyboardInterrupt:
        print("rths: interrupted", file=sys.stderr)
        return EXIT_FAIL
    except Exception as e:                  # noqa: BLE001 -- the one top-level handler
        return _handle(e, a)


def _handle(e: Exception, a) -> int:
    """Exit code and one-line message of an error that reached the top."""
    import traceback
    from ..keys import KeyFileError
    from ..link import LinkError
    from ..testdesc import TestFileError
    from .common import OutputExists
    if getattr(a, "debug", False):
        traceback.print_exc()
    if isinstance(e, TestFileError):        # an invalid test file: the message names the key
        print(f"rths: {e}", file=sys.stderr)
        return EXIT_USAGE
    if isinstance(e, KeyFileError):         # the message names the key file, never a key byte
        print(f"rths: key file refused: {e}", file=sys.stderr)
        return EXIT_USAGE
    if isinstance(e, OutputExists):
        print(f"rths: {e}", file=sys.stderr)
        return EXIT_USAGE
    from ..runfile import DiskFull
    if isinstance(e, DiskFull) or (isinstance(e, OSError) and e.errno == 28):  # ENOSPC
        print(f"rths: DISK FULL or write error: {e}", file=sys.stderr)
        return EXIT_DISK
    if isinstance(e, OSError) and getattr(e, "filename", None):
        print(f"rths: {e.filename}: {e.strerror}", file=sys.stderr)
        return EXIT_USAGE if e.errno in (2, 13, 20, 21) else EXIT_FAIL
    if isinstance(e, LinkError):
        return link_exit(e)
    print(f"rths: error: {type(e).__name__}: {e}" +
          ("" if getattr(a, "debug", False) else " (rths --debug ... shows the traceback)"),
          file=sys.stderr)
    return EXIT_FAIL
