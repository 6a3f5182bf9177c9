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
import importlib
import os
import sys

# The host's linear algebra is small (matrices of a few hundred rows at most) and sweeps run
# one process per core: OpenBLAS's thread pool only costs start-up (~50-70 ms of `import
# numpy` on this machine).  A user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .. import __version__
from .common import EXIT_DISK, EXIT_FAIL, EXIT_USAGE, link_exit

# the command groups (modules with register(subparsers)), in the order of the help listing
GROUP_MODULES = ("rths.cli.analysis", "rths.cli.characterize", "rths.cli.keys", "rths.cli.sweep",
                 "rths.cli.sim", "rths.cli.run", "rths.cli.target", "rths.cli.opensees", "rths.monitor.cli")
# command -> its group: `rths COMMAND ...` imports and registers that group only (start-up:
# argparse builds one group's parsers, not all 25).  tests/host/test_startup.py checks that
# this table is exactly what the groups register.
COMMANDS = {
    "gm": "rths.cli.analysis", "check": "rths.cli.analysis", "damper-id": "rths.cli.analysis",
    "report": "rths.cli.analysis", "characterize": "rths.cli.characterize", "key": "rths.cli.keys",
    "sweep": "rths.cli.sweep", "compile": "rths.cli.sim", "sil": "rths.cli.sim", "migrate": "rths.cli.sim",
    "run": "rths.cli.run", **{c: "rths.cli.target" for c in (
        "upload", "load", "arm", "start", "stop", "hold", "abort", "reset", "disarm", "status", "record")},
    "import-opensees": "rths.cli.opensees",
    "monitor": "rths.monitor.cli", "spy": "rths.monitor.cli", "replay": "rths.monitor.cli",
}


def __getattr__(name):
    if name == "GROUPS":          # every group module, imported (tests, the full help)
        return tuple(importlib.import_module(m) for m in GROUP_MODULES)
    raise AttributeError(name)


def _command_of(argv) -> str | None:
    """The subcommand of argv (the first word that is not an option), if it is known."""
    for w in argv:
        if w == "--":
            return None
        if not w.startswith("-"):
            return w if w in COMMANDS else None
    return None


def build_parser(argv=None):
    """The argument parser; with argv naming a known command, only that command's group
    is registered (the same parser for that command, built in a fraction of the time)."""
    cmd = _command_of(argv) if argv is not None else None
    mods = (COMMANDS[cmd],) if cmd else GROUP_MODULES
    p = argparse.ArgumentParser(prog="rths", description="RTHS controller host tools",
                                epilog="exit codes: 0 ok, 1 rejected/failed, 2 usage or invalid input "
                                       "(test, key or output file), 3 target timeout, 4 unstable "
                                       "(rths check), 5 disk full or write error (run data kept)")
    p.add_argument("--version", action="version", version=f"rths {__version__}")
    p.add_argument("--debug", action="store_true",
                   help="print the Python traceback of an error (for a bug report)")
    sub = p.add_subparsers(dest="cmd", metavar="COMMAND")
    for m in mods:
        importlib.import_module(m).register(sub)
    return p


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    p = build_parser(argv)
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
