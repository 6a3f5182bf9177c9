"""`rths import-opensees SCRIPT`: an openseespy (.py) or Tcl (.tcl) model -> the test file's
[fe] section (host/rths/opensees_import.py, docs/fe.md "Import")."""
import sys
from pathlib import Path


def _cmd_import(a):
    from ..opensees_import import ImportFailed, import_file, to_toml
    try:
        res = import_file(a.script)
    except ImportFailed as e:
        print(f"rths import-opensees: {e}", file=sys.stderr)
        return 1
    fe = res.fe
    print(f"{a.script}: {res.commands} commands -> {len(fe.get('nodes', []))} nodes, "
          f"{len(fe.get('elements', []))} elements, {len(fe.get('materials', []))} materials, "
          f"{len(fe.get('sections', []))} sections, {len(fe.get('time_series', []))} time series, "
          f"{len(fe.get('recorders', []))} recorders")
    for n in res.notes:
        print(f"  note: {n}")
    if res.ignored:
        print(f"  ignored ({len(res.ignored)} calls: analysis control, queries and output; the "
              "test file sets the analysis):")
        groups = {}
        for i in res.ignored:
            groups.setdefault((i.file, i.line, i.command, i.reason), 0)
            groups[(i.file, i.line, i.command, i.reason)] += 1
        for (f, ln, cmd, why), cnt in groups.items():
            times = f" (x{cnt})" if cnt > 1 else ""
            print(f"    {Path(f).name if f else 'line'}:{ln}: {cmd}{times}: {why}")
    if res.analysis:
        integ = res.analysis.get("integrator")
        tr = res.analysis.get("transient", [])
        steps = sum(t["steps"] for t in tr)
        dts = sorted({t["dt"] for t in tr})
        print(f"  the script's transient analysis: integrator {' '.join(map(str, integ or ['?']))}, "
              f"{steps} steps of dt {', '.join(map(str, dts)) or '?'} s")
    if res.unsupported:
        print(f"  NOT SUPPORTED ({len(res.unsupported)}):", file=sys.stderr)
        for u in res.unsupported:
            print(f"    {u}", file=sys.stderr)
        if not a.partial:
            print("rths import-opensees: the model uses unsupported commands (listed above); "
                  "nothing written (--partial writes the rest)", file=sys.stderr)
            return 2
    text = to_toml(res, Path(a.script).name)
    out = a.out or str(Path(a.script).with_suffix(".fe.toml"))
    if Path(out).exists() and not a.overwrite:
        print(f"rths import-opensees: {out} exists (--overwrite to replace it)", file=sys.stderr)
        return 2
    Path(out).write_text(text)
    print(f"wrote {out}")
    return 0


def register(sub) -> None:
    """Register `rths import-opensees` on an argparse subparsers object."""
    p = sub.add_parser("import-opensees", help="import an OpenSees model (openseespy .py or Tcl .tcl)",
                       description="Run an openseespy script against a recording stand-in of the "
                                   "openseespy.opensees module (or interpret a Tcl script) and write "
                                   "the test file's [fe] section. Unsupported commands are listed with "
                                   "their line; analysis and output commands are listed as ignored.",
                       epilog="exit codes: 0 written, 1 the script failed, 2 unsupported commands "
                              "(nothing written without --partial) or an existing output")
    p.add_argument("script")
    p.add_argument("-o", "--out", help="output TOML (default: SCRIPT with .fe.toml)")
    p.add_argument("--partial", action="store_true", help="write the supported part anyway")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output")
    p.set_defaults(func=_cmd_import)
