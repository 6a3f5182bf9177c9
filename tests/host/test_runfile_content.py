"""Run files hold only the configured channels, compressed, with units, descriptions
(DOFs and actuators numbered from 1, as in the TOML) and metadata; the .mat loads in
scipy with `units`, `descriptions`, `metadata` and numbers as numbers.

The channel subset is checked against a reference written here from the rule of
firmware/include/rths/telem_select.h applied to the test description (rths.testdesc),
independently of the firmware's implementation that the SIL runner uses."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCEN = ROOT / "hil" / "scenarios"


def expected_channels(desc):
    """The rule of rths/telem_select.h, from the test description."""
    from rths import channels
    names = ["t", "tick", "state", "fault"]
    for k, a in enumerate(desc.actuators):
        names += [f"act{k}.target", f"act{k}.cmd", f"act{k}.disp", f"act{k}.force"]
        if a.get("mr"):
            names += [f"act{k}.i_cmd", f"act{k}.i_meas"]
    a0 = desc.actuators[0]
    if a0["compensator"].get("kind") == "ats":
        names += ["ats.a0", "ats.a1", "ats.a2", "ats.amp", "ats.delay"]
    names += [f"mon{k}" for k in range(len(desc.monitor))]
    if a0.get("iff"):
        names.append("iff.qd")
    if a0.get("mr"):
        names.append("mr.f_desired")
    names += ["ag", "tick_ns"]
    order = channels.names()
    return sorted(names, key=order.index)


def sil(tmp_path, scenario, *extra):
    out = tmp_path / f"{Path(scenario).stem}.h5"
    r = subprocess.run([sys.executable, "-m", "rths.cli", "sil", str(SCEN / scenario), "--set",
                        'test.duration="0.5 s"', "-o", str(out), "--mat", *extra], capture_output=True,
                       text=True, cwd=ROOT, timeout=300)
    if "ground motion" in r.stderr and r.returncode == 2:
        pytest.skip(r.stderr)
    assert out.exists(), r.stdout + r.stderr
    return out


@pytest.mark.parametrize("scenario", ["seed001_damped.toml", "seed003_rths_m2.toml", "seed000_ats_w1.toml"])
def test_only_the_configured_channels(tmp_path, scenario, gm_dir):
    h5py = pytest.importorskip("h5py")
    from rths import testdesc
    desc = testdesc.load(SCEN / scenario)
    p = sil(tmp_path, scenario)
    with h5py.File(p, "r") as f:
        g = f["channels"]
        got = [k for k in g if not k.startswith("truth.") and k not in ("seq", "x_d", "x_m", "f_m")]
        truth = sorted(k for k in g if k.startswith("truth."))
        from rths import channels
        assert sorted(got, key=channels.names().index) == expected_channels(desc)
        assert truth == sorted(f"truth.act{k}.{q}" for k in range(len(desc.actuators))
                               for q in ("disp", "force", "vel"))
        assert len(got) < len(channels.names())           # not the 67 of the whole table
        d = g["act0.disp"]
        assert d.compression == "gzip" and d.shuffle and d.attrs["unit"] == "m"
        assert "actuator 1" in d.attrs["description"]      # act0 is the TOML's first [[actuator]]
        for k, dof in enumerate(desc.monitor):
            assert g[f"mon{k}"].attrs["description"].startswith(f"displacement of DOF {dof + 1} ")


def test_mat_has_units_descriptions_and_metadata(tmp_path, gm_dir):
    from scipy.io import loadmat
    from rths import runfile, testdesc
    desc = testdesc.load(SCEN / "seed001_damped.toml")
    p = sil(tmp_path, "seed001_damped.toml")
    m = loadmat(str(p.with_suffix(".mat")), simplify_cells=True)
    ch, units, descs, meta, sm = m["channels"], m["units"], m["descriptions"], m["metadata"], m["summary"]
    assert set(ch) == set(units) == set(descs)
    assert units["act0_disp"] == "m" and units["act0_force"] == "N" and units["t"] == "s"
    assert units["ag"] == "m/s^2"
    assert descs["mon0"].startswith(f"displacement of DOF {desc.monitor[0] + 1} ")
    assert meta["test_name"] == desc.name and meta["kind"] == "sil"
    assert isinstance(meta["rate_hz"], float) and meta["rate_hz"] == desc.rate_hz
    assert isinstance(meta["schema_version"], int) and meta["rths_version"]
    # numbers as numbers: peak drifts an array of floats (one per monitored DOF), not text
    pk = np.atleast_1d(sm["peak_drift_m"])
    assert pk.dtype.kind == "f" and pk.size == len(desc.monitor)
    assert isinstance(sm["samples_received"], int) and sm["final_state"] == "DONE"
    h = runfile.read(p)
    assert np.array_equal(ch["act0_disp"], h["channels"]["act0.disp"])
    assert h["summary"]["peak_drift_m"] == pytest.approx(list(pk), rel=0, abs=0)
