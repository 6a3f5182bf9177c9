"""`rths import-opensees` (host/rths/opensees_import.py): an openseespy script and the same
model in Tcl, imported and run by the firmware's FE step, give the trajectories OpenSees
writes when it runs the script itself (its own recorders, its own KRAlphaExplicit
analysis); unsupported commands are listed with their lines and nothing is written."""
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import fe_model_ctypes as fm
import opensees_fe as osf

HERE = Path(__file__).resolve().parent
SCRIPTS = HERE / "scripts"
ROOT = HERE.parents[1]
RTHS = ROOT / ".venv" / "bin" / "rths"
TOL_IMPORT = 1e-10  # the same floating-point model as OpenSees: ~1e-12 measured

from rths.opensees_import import import_file, to_toml  # noqa: E402

needs = [pytest.mark.skipif(not fm.available(), reason="librthsfemodel.so not built"),
         pytest.mark.skipif(osf.ops is None, reason="openseespy not installed")]


def _opensees_runs(script, tmp):
    """OpenSees runs the script itself (a fresh interpreter) in a copy of the folder."""
    work = tmp / "run"
    shutil.copytree(SCRIPTS, work)
    r = subprocess.run([sys.executable, str(work / script.name)] if script.suffix == ".py"
                       else [sys.executable, "-c", "raise SystemExit(3)"],
                       cwd=work, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return work


def _ours(fe, steps):
    m = fm.FeModel(fe)
    m.prepare(kind="KR", dt=0.01, rho=0.8, weighting="displacement", commit="alpha")
    return m, m.run(steps)["rec"]


@pytest.mark.parametrize("mark", [0])
def test_openseespy_script_same_trajectories(tmp_path, mark):
    for n in needs:
        if n.args[0]:
            pytest.skip(n.kwargs["reason"])
    res = import_file(SCRIPTS / "frame_hinges.py")
    assert res.ok, [str(u) for u in res.unsupported]
    # through the TOML the user gets
    fe = tomllib.loads(to_toml(res))["fe"]
    assert fe["solver"]["start"] == "zero_accel"  # the script has no setNodeAccel
    work = _opensees_runs(SCRIPTS / "frame_hinges.py", tmp_path)
    roof = np.loadtxt(work / "roof.out")
    hinge = np.loadtxt(work / "hinge.out")
    base = np.loadtxt(work / "base.out")
    steps = roof.shape[0]
    assert steps == 800
    m, rec = _ours(fe, steps)
    names = m.rec_names
    k_roof = names.index("roof_n301_d1")
    e = np.abs(rec[:, k_roof] - roof[:, 1]).max() / np.abs(roof[:, 1]).max()
    print(f"roof: {e:.2e} of the peak {np.abs(roof[:, 1]).max():.4f} m")
    assert e <= TOL_IMPORT
    h = [k for k, nm in enumerate(names) if nm.startswith("hinge_e")]
    e = np.abs(rec[:, h[0]] - hinge.reshape(steps, -1)[:, 0]).max() / np.abs(hinge).max()
    print(f"hinge rotation: {e:.2e}")
    assert e <= TOL_IMPORT
    b = [k for k, nm in enumerate(names) if nm.startswith("base_n")]
    bs_o, bs_r = rec[:, b].sum(axis=1), base.reshape(steps, -1).sum(axis=1)
    e = np.abs(bs_o - bs_r).max() / np.abs(bs_r).max()
    print(f"base shear: {e:.2e}")
    assert e <= TOL_IMPORT


def test_tcl_script_same_model_as_python():
    for n in needs:
        if n.args[0]:
            pytest.skip(n.kwargs["reason"])
    py = import_file(SCRIPTS / "frame_hinges.py")
    tcl = import_file(SCRIPTS / "frame_hinges.tcl")
    assert tcl.ok, [str(u) for u in tcl.unsupported]
    for key in ("nodes", "fix", "equal_dof", "materials"):
        assert sorted(map(str, py.fe[key])) == sorted(map(str, tcl.fe[key])), key
    assert len(py.fe["elements"]) == len(tcl.fe["elements"]) == 27
    # same trajectories up to the Rayleigh coefficients (given by hand in the Tcl file):
    # run both with the Tcl file's damping
    fe_py = dict(py.fe, damping=tcl.fe["damping"], recorders=tcl.fe["recorders"])
    _, a = _ours(fe_py, 300)
    _, b = _ours(tcl.fe, 300)
    assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()


def test_unsupported_commands_listed_with_lines(tmp_path):
    res = import_file(SCRIPTS / "unsupported.py")
    got = {(u.line, u.command) for u in res.unsupported}
    for line, cmd in ((10, "uniaxialMaterial"), (12, "element"), (13, "rayleigh"), (17, "eleLoad")):
        assert (line, cmd) in got, (line, cmd, sorted(got))
    reasons = " ".join(u.reason for u in res.unsupported)
    assert "initial stiffness" in reasons
    notes = " ".join(str(n) for n in res.notes)
    assert "unsupported.py:20" in notes and "static analysis" in notes
    assert "unsupported.py:21" in notes and "constant" in notes
    # the load pattern held constant at its value at t = 1 (10 x 0.1)
    pat = res.fe["patterns"][0]
    ts = next(s for s in res.fe["time_series"] if s["tag"] == pat["series"])
    assert ts["type"] == "Constant" and abs(ts["factor"] - 1.0) < 1e-12
    # CLI: listed on stderr with lines, exit 2, nothing written
    out = tmp_path / "u.toml"
    r = subprocess.run([str(RTHS), "import-opensees", str(SCRIPTS / "unsupported.py"), "-o", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "unsupported.py:12: element" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_script_error_named(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import openseespy.opensees as ops\nops.model('basic', '-ndm', 2, '-ndf', 3)\n"
                   "x = 1 / 0\n")
    r = subprocess.run([str(RTHS), "import-opensees", str(bad)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 1
    assert "bad.py:3" in r.stderr and "ZeroDivisionError" in r.stderr
    assert "Traceback" not in r.stderr
