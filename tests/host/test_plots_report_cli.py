"""Plots, the one-page report (arrays and HDF5), and the CLI subcommands."""
import json

import numpy as np
import pytest

from rths import cli, plots, report
from rths import stability as st

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
MIN_PNG_BYTES = 5000            # a real figure, not an empty canvas


def _is_png(p):
    return p.exists() and p.read_bytes()[:8] == PNG_MAGIC and p.stat().st_size > MIN_PNG_BYTES


@pytest.fixture
def run():
    dt = 1 / 1024
    t = np.arange(4096) * dt
    xd = 0.01 * np.sin(2 * np.pi * 1.0 * t) + 0.004 * np.sin(2 * np.pi * 2.5 * t)
    xm = 0.97 * np.interp(t - 0.008, t, xd)
    return t, xd, xm, 2e5 * xm


def test_every_plot_writes_a_png(tmp_path, run):
    t, xd, xm, f = run
    paths = [
        plots.desired_vs_measured(t, xd, xm, tmp_path / "a.png"),
        plots.tracking_error(t, xd, xm, tmp_path / "b.png"),
        plots.synchronization_subspace(xd, xm, tmp_path / "c.png"),
        plots.hysteresis(xm, f, tmp_path / "d.png"),
        plots.story_drifts(t, np.stack([xd, 0.5 * xd, 0.2 * xd], 1) / 3.0, tmp_path / "e.png"),
        plots.ats_estimates(t, np.full(t.size, 1.03), np.full(t.size, 0.008), np.full(t.size, 3.2e-5),
                            path=tmp_path / "f.png"),
        plots.pole_map(st.poles(st.Loop(st.cr(), 1.0, 0.25, 39.5, 1 / 1024, k_exp=39.5, delay=3e-3)),
                       tmp_path / "g.png"),
        plots.curves([0, 1, 2], [[0, 1, 2], [0, 2, 4]], tmp_path / "h.png", labels=["a", "b"]),
    ]
    assert all(_is_png(p) for p in paths)


def test_report_from_arrays(tmp_path, run):
    t, xd, xm, f = run
    r = report.report_from_arrays(tmp_path, t, xd, xm, f_m=f, extra={"scheme": "CR"}, title="test run")
    assert _is_png(r["png"])
    page = r["html"].read_text()
    assert "test run" in page and "NPE_pct" in page and "data:image/png;base64" in page and "CR" in page
    d = json.loads(r["json"].read_text())
    assert d["J1_ms"] == pytest.approx(8.0, abs=1.0)          # 8 ms delay, 1 sample = 0.98 ms
    assert abs(d["FEI_delay_s"] - 0.008) < 0.5e-3


def test_report_from_h5(tmp_path, run):
    h5py = pytest.importorskip("h5py")
    t, xd, xm, f = run
    p = tmp_path / "run.h5"
    with h5py.File(p, "w") as fh:
        g = fh.create_group("channels")
        g.attrs["dt"] = 1 / 1024
        g["x_t"] = xd
        g["x_m"] = xm
        g["force"] = f
    r = report.report_from_h5(p, tmp_path / "out")
    assert _is_png(r["png"]) and r["indices"]["measured channel"] == "x_m"
    with pytest.raises(KeyError, match="nope"):
        report.report_from_h5(p, tmp_path / "out2", desired="nope")
    assert cli.main(["report", str(p), "--out", str(tmp_path / "out3")]) == 0


def test_cli_help_and_subcommands(tmp_path, capsys):
    for sub in ("gm", "check", "damper-id", "report"):
        with pytest.raises(SystemExit) as e:
            cli.main([sub, "--help"])
        assert e.value.code == 0
    assert cli.main([]) == 0
    # check: exit 0 when stable, 1 when unstable (critical delay 6.37 ms for T = 1 s, 2 %, all experimental)
    assert cli.main(["check", "--period", "1", "--delay", "0.005"]) == 0
    assert cli.main(["check", "--period", "1", "--delay", "0.007", "--png", str(tmp_path / "p.png")]) == 4  # unstable: its own code
    out = capsys.readouterr().out
    assert "critical delay: 6.36" in out and _is_png(tmp_path / "p.png")


def test_cli_gm(tmp_path, gm_dir, capsys):
    out = tmp_path / "gm.csv"
    assert cli.main(["gm", str(gm_dir / "elCentro.AT2"), "--dt", str(1 / 256), "--pga", "0.4", "--out", str(out)]) == 0
    d = np.loadtxt(out, delimiter=",", skiprows=1)
    assert np.max(np.abs(d[:, 1])) == pytest.approx(0.4 * 9.80665, rel=1e-9)
    assert d[1, 0] == pytest.approx(1 / 256)
    assert "NPTS=" in capsys.readouterr().out


def test_damper_csv_roundtrip(tmp_path):
    from rths import damper_id as di
    tests = di.generate_tests(di.MaxwellParams(15e6, 773e3, 0.4), freqs=(1.0,), cycles=2)
    p = tmp_path / "t.csv"
    di.save_test_csv(tests[0], p)
    t2 = di.load_test_csv(p)
    assert t2.freq == pytest.approx(1.0, rel=0.01)
    np.testing.assert_allclose(t2.force, tests[0].force, rtol=1e-9)
