"""`rths check TEST.toml` (the MDOF whole-loop check) on the scenario files: the SDOF path
agrees with it, and the verdict is what the SIL does (unstable -> the run trips, stable ->
DONE).  Scenarios 2-4 use parts the linear check does not model (modified Newmark,
hybrid-damper IFF + MR, command shaping): it says so instead of guessing."""
import tomllib

import numpy as np
import pytest
from conftest import ROOT

from rths import cli, sil, testdesc
from rths.preflight import sdof_check
from rths import stability_mdof as sm
from rths.cli.characterize import mdof_check
from rths.groundmotion import find_ground_motion_dir

SCEN = ROOT / "hil" / "scenarios"
TOL_SDOF = 1e-6


def _gm():
    d = find_ground_motion_dir(ROOT)
    if d is None or not (d / "RSN6_IMPVALL.I_I-ELC180.AT2").exists():
        pytest.skip("PEER ground motions not found (set RTHS_GM_DIR)")
    return d / "RSN6_IMPVALL.I_I-ELC180.AT2"


def _desc(name, mod=None):
    p = SCEN / name
    raw = tomllib.loads(p.read_text())
    if "ground_motion" in raw:
        raw["ground_motion"]["file"] = str(_gm())
    if mod:
        mod(raw)
    return testdesc.parse(raw, p)


@pytest.mark.parametrize("delay_ms,period", [(0, 0.5), (2, 0.5), (5, 0.5), (10, 1.0), (5, 1.0), (10, 0.25)])
def test_scenario1_verdict_is_the_sil_outcome_and_the_sdof_value(delay_ms, period):
    k = (2 * np.pi / period) ** 2
    c = 2 * 0.02 * 2 * np.pi / period

    def mod(raw):
        raw["structure"]["damping"]["matrix"] = [[c]]          # bare numbers in damping.unit (SI)
        raw["actuator"][0]["k_est"] = f"{k!r} N/m"
        raw["emulator"]["actuator"][0]["delay"] = f"{delay_ms} ms"
        raw["emulator"]["actuator"][0]["specimen"]["k"] = f"{k!r} N/m"
    d = _desc("seed002_sdof_delay.toml", mod)
    r = sm.check_desc(d, margins=False)
    L_sdof = sdof_check(d)
    assert L_sdof[0] is not None
    rho_sdof = float(L_sdof[1].split("max|z| = ")[1].split()[0])
    assert abs(r["rho"] - rho_sdof) < TOL_SDOF
    out = sil.run_test(d)
    done = out["final_state"] == "DONE"
    growth = (r["rho"] - 1.0) * d.duration / d.dt    # log growth over the run
    if r["stable"]:
        assert done
    elif growth > 3.0:                               # fast enough to reach a limit in 12 s
        assert not done


def test_scenario5_files():
    gm_ok = _gm()  # noqa: F841
    v_ats, _ = mdof_check(_desc("benchmark_ats.toml"), margins=False)
    v_mff, _ = mdof_check(_desc("benchmark_mff.toml", lambda r: r["actuator"][0]["compensator"].update(
        delay="23.68 ms")), margins=False)
    assert v_ats is True and v_mff is False              # SIL: ATS DONE, MFF HOLD at 14.4 s (docs)


@pytest.mark.parametrize("name,why", [("seed001_undamped.toml", "newmark-modified"),
                                      ("seed003_rths_m2.toml", "IFF"),
                                      ("seed000_mff.toml", "every 3 ticks")])
def test_unmodelled_parts_are_named(name, why):
    v, txt = mdof_check(_desc(name), margins=False)
    assert v is None and why in txt


def test_cli_check_file_exit_codes(capsys):
    assert cli.main(["check", str(SCEN / "benchmark_ats.toml")]) == 0
    assert "STABLE" in capsys.readouterr().out
    assert cli.main(["check", str(SCEN / "benchmark_mff.toml")]) == 4       # EXIT_UNSTABLE
