"""Exit codes of the `rths` subcommands scripts rely on: 0 ok, 1 rejected/failed,
2 usage or invalid input - test file, key file, an existing output (a clean message, no
traceback), 3 target timeout, 4 unstable (rths check), 5 disk full (tests/link/
test_disk_full.py); and the console's bad-input corpus (CORPUS)."""
from __future__ import annotations

import os
import time

import numpy as np
import pytest

from rtchain import ROOT, URL, rths
from rths.cli import main as cli

SDOF = """
[test]
duration = "2 s"
[rates]
tick = "1024 Hz"
[structure]
mass = ["1000 kg"]
[[actuator]]
between = ["ground", 1]
k_est = "100 kN/m"
[actuator.limits]
stroke = "0.2 m"
velocity = "2 m/s"
force = "50 kN"
[[load]]
type = "sine_train"
dof = 1
amplitude = "1 kN"
period = "0.5 s"
cycles = 2
[integrator]
kind = "cr"
[emulator]
seed = 1
[[emulator.actuator]]
model = "delay_lag"
delay = "{delay}"
order = 0
[emulator.actuator.specimen]
model = "msd"
k = "{k}"
[emulator.actuator.sensors]
disp_noise = "0 m"
force_noise = 0
"""


def _toml(tmp_path, text, name="t.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("text,needle", [
    ("x = [", "not valid TOML"),
    (SDOF.replace('mass = ["1000 kg"]', 'mass = ["-1 kg"]').format(delay="0 ms", k="100 kN/m"),
     "structure.mass"),
    (SDOF.replace('stroke = "0.2 m"', 'stroke = "3 parsec/s"').format(delay="0 ms", k="100 kN/m"),
     "stroke"),
])
@pytest.mark.parametrize("cmd", ["run", "sil", "compile"])
def test_bad_test_file_exits_2(tmp_path, capsys, text, needle, cmd):
    p = _toml(tmp_path, text)
    extra = [str(tmp_path / "o.blob")] if cmd == "compile" else []
    assert cli([cmd, str(p), *extra]) == 2
    assert needle in capsys.readouterr().err


def test_bad_test_file_console_message_without_traceback(tmp_path):
    r = rths("run", _toml(tmp_path, "x = ["))
    assert r.returncode == 2 and "not valid TOML" in r.stderr and "Traceback" not in r.stderr


def test_usage_errors_exit_2():
    for argv in (["run"], ["status", "--no-such-flag"], ["record"]):
        with pytest.raises(SystemExit) as e:
            cli(argv)
        assert e.value.code == 2, argv
    with pytest.raises(SystemExit) as e:
        cli(["run", "--help"])
    assert e.value.code == 0


def test_unreachable_target_exits_3(netns, tmp_path):
    """Nothing listens in this private namespace: no heartbeat within --timeout."""
    for args in (["status"], ["arm"], ["stop"], ["hold"], ["upload", str(_toml(tmp_path, SDOF.format(
            delay="0 ms", k="100 kN/m")))], ["run", str(tmp_path / "t.toml")]):
        assert cli([*args, "--lcm-url", URL, "--timeout", "0.3"]) == 3, args
    # and as a console script: a clean message
    r = rths("status", "--lcm-url", URL, "--timeout", "0.3", timeout=30)
    assert r.returncode == 3 and "target timeout" in r.stderr and "Traceback" not in r.stderr


def test_unstable_test_refused_unless_forced(tmp_path, capsys):
    """An SDOF whose whole stiffness is experimental (k = 10 MN/m, m = 1000 kg: omega =
    100 rad/s) behind a 30 ms uncompensated delay: the stability module predicts
    max|z| > 1 -> exit 1 before any target is contacted."""
    from rths import stability as st, testdesc
    p = _toml(tmp_path, SDOF.format(delay="30 ms", k="10 MN/m"))
    d = testdesc.load(p)
    from rths.preflight import stability_check
    ok, msg = stability_check(d)
    assert ok is False, msg
    # the verdict is the stability module's for this loop (m = 1000 kg, k = 1e7 N/m, k_exp = k)
    L = st.Loop(st.cr(), 1000.0, 0.0, 1e7, 1 / 1024, k_exp=1e7, k_est=1e5, delay=0.03)
    assert st.spectral_radius(L) > 1
    assert cli(["run", str(p), "--lcm-url", URL, "--timeout", "0.3"]) == 1
    out = capsys.readouterr()
    assert "UNSTABLE" in out.out and "refusing" in out.err
    # an ideal actuator is stable
    ok, msg = stability_check(testdesc.load(_toml(tmp_path, SDOF.format(delay="0 ms", k="100 kN/m"), "s.toml")))
    assert ok is True, msg


def test_not_checked_for_the_wall():
    from rths import testdesc
    from rths.preflight import stability_check
    import os
    if not os.environ.get("RTHS_GM_DIR") and not (ROOT.parent / "shared" / "data" / "ground-motions").is_dir():
        pytest.skip("ground motions not found")
    ok, msg = stability_check(testdesc.load(ROOT / "hil" / "scenarios" / "seed001_damped.toml"))
    assert ok is None and "not checked" in msg


def test_sil_run_file(tmp_path):
    """`rths sil` writes the run-file layout (the real run's) with every RUNNING sample."""
    from rths import runfile
    p = _toml(tmp_path, SDOF.format(delay="0 ms", k="100 kN/m"))
    assert cli(["sil", str(p), "-o", str(tmp_path / "s.h5"), "--mat"]) == 0
    f = runfile.read(tmp_path / "s.h5")
    s = f["summary"]
    assert s["samples_expected"] == s["samples_received"] == 2 * 1024 - 1 and s["samples_lost"] == 0
    assert s["final_state"] == "DONE"
    assert (tmp_path / "s.mat").exists()
    # ideal actuator: measured = commanded, so NPE/RMS are tiny (one-tick lag of a 2 Hz sine:
    # RMS ~ 2 pi f dt / sqrt(2) x 100 % at most)
    assert s["RMS_pct"] < 100 * 2 * np.pi * 2 / 1024


# ---- bad-input corpus of the console (issue 13 items 1, 3, 7, 8) ---------------------
# Each row: a setup that builds the defective input, the argv, the expected exit code and
# the text the message must contain (naming the key, file or option).  No row contacts a
# target: a refused key file or an existing output stops the command before any traffic.
def _keyfile(d, mode=0o600, folder_mode=0o700, text=None):
    from rths import keys
    d.mkdir(mode=0o700, parents=True, exist_ok=True)
    os.chmod(d, 0o700)
    p = d / "link.key"
    if text is None:
        keys.new_key(p)
    else:
        p.write_text(text)
    os.chmod(p, mode)
    os.chmod(d, folder_mode)
    return p


def _fifo(d):
    d.mkdir(mode=0o700)
    p = d / "link.key"
    os.mkfifo(p, 0o600)
    return p


def _symlink(d):
    real = _keyfile(d / "real")
    os.symlink(real, d / "link.key")
    return d / "link.key"


def _exists(tmp_path, name):
    p = tmp_path / name
    p.write_text("keep me\n")
    return p


T = "{test}"          # the valid SDOF test file
UNSTABLE = "{unstable}"
K = "{key}"           # the key file the row's setup made
O = "{out}"           # an output file that exists
LINK = ["--lcm-url", URL, "--timeout", "0.3"]
KEY_CMDS = ["upload", "load", "arm", "start", "stop", "hold", "abort", "reset", "disarm", "status",
            "record"]

CORPUS = [
    # (id, key setup, argv, exit code, message)
    ("check-unstable", None, ["check", "--period", "1", "--delay", "0.007"], 4, "UNSTABLE"),
    ("check-no-stiffness", None, ["check"], 2, "give --period or --k"),
    ("compile-exists", None, ["compile", T, O], 2, "exists: refusing to overwrite"),
    ("sil-exists", None, ["sil", T, "-o", O], 2, "exists: refusing to overwrite"),
    ("run-exists", None, ["run", T, "-o", O, *LINK], 2, "exists: refusing to overwrite"),
    ("record-exists", None, ["record", "-o", O, *LINK], 2, "exists: refusing to overwrite"),
    ("gm-exists", None, ["gm", "{at2}", "--out", O], 2, "exists: refusing to overwrite"),
    ("damper-id-exists", None, ["damper-id", "--toml", O, "--iters", "1"], 2, "exists: refusing"),
    ("run-force-gone", None, ["run", T, "--force", *LINK], 2, "--run-unstable"),
    ("run-unstable-refused", None, ["run", UNSTABLE, *LINK], 1, "--run-unstable to run it anyway"),
    ("sil-missing-with-set", None, ["sil", "{tmp}/missing.toml", "--set", "test.duration=1"], 2,
     "missing.toml"),
    ("set-bad-path", None, ["sil", T, "--set", "actuator[7].k_est=1"], 2, "actuator"),
    ("set-no-equals", None, ["compile", T, "{tmp}/o.blob", "--set", "test.duration"], 2, "KEY=VALUE"),
    ("report-not-hdf5", None, ["report", O], 1, "--debug"),
    ("gm-missing", None, ["gm", "{tmp}/none.AT2"], 2, "none.AT2"),
] + [
    (f"{cmd}-key-{case}", case, [cmd, *(["{blob}"] if cmd == "upload" else []),
                                 *(["-o", "{tmp}/rec.h5"] if cmd == "record" else []), *LINK,
                                 "--key", K], 2, msg)
    for cmd in KEY_CMDS
    for case, msg in (("mode0644", "mode 0644"), ("fifo", "not a regular file"))
] + [
    (f"arm-key-{case}", case, ["arm", *LINK, "--key", K], 2, msg)
    for case, msg in (("world-writable-folder", "can write there"), ("group-writable-folder",
                      "can write there"), ("malformed", "not a key file"), ("missing", "cannot read"),
                      ("symlink", "not a regular file"), ("directory", "not a regular file"),
                      ("mode0640", "mode 0640"), ("mode0604", "mode 0604"), ("empty", "key"))
] + [
    ("run-key-mode0644", "mode0644", ["run", T, *LINK, "--key", K], 2, "mode 0644"),
    ("env-key-missing", "env-missing", ["arm", *LINK], 2, "cannot read"),
    ("env-key-fifo", "env-fifo", ["hold", *LINK], 2, "not a regular file"),
    ("key-show-fifo", "fifo", ["key", "show", K], 2, "not a regular file"),
    ("key-show-world-writable", "world-writable-folder", ["key", "show", K], 2, "can write there"),
]


def _key_setup(case, d):
    if case is None:
        return None
    if case in ("fifo", "env-fifo"):
        return _fifo(d)
    if case in ("missing", "env-missing"):
        return d / "none.key"
    if case == "symlink":
        return _symlink(d)
    if case == "directory":
        d.mkdir(mode=0o700)
        return d
    if case == "malformed":
        return _keyfile(d, text="rths-key-v1 5 abcd\n")
    if case == "empty":
        return _keyfile(d, text="")
    if case.startswith("mode"):
        return _keyfile(d, mode=int(case[4:], 8))
    return _keyfile(d, folder_mode=0o777 if case.startswith("world") else 0o770)


@pytest.mark.parametrize("row", CORPUS, ids=[r[0] for r in CORPUS])
def test_console_bad_input_corpus(tmp_path, capsys, monkeypatch, row, gm_dir):
    rid, case, argv, code, msg = row
    key = _key_setup(case, tmp_path / "k")
    monkeypatch.delenv("RTHS_KEY", raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "cfg"))
    if case and case.startswith("env-"):
        monkeypatch.setenv("RTHS_KEY", str(key))
    test = _toml(tmp_path, SDOF.format(delay="0 ms", k="100 kN/m"), "t.toml")
    unstable = _toml(tmp_path, SDOF.format(delay="30 ms", k="10 MN/m"), "u.toml")
    from rths.schema import actuator_only_blob
    blob = tmp_path / "t.blob"
    blob.write_bytes(actuator_only_blob(1024.0, 1.0, 0.01, [0.0]))
    out = _exists(tmp_path, "exists.out")
    at2 = sorted(gm_dir.glob("*.AT2"))[0]
    sub = {T: str(test), UNSTABLE: str(unstable), K: str(key), O: str(out), "{tmp}": str(tmp_path),
           "{blob}": str(blob), "{at2}": str(at2)}
    args = []
    for x in argv:
        for k, v in sub.items():
            x = x.replace(k, v)
        args.append(x)
    t0 = time.monotonic()
    assert cli(args) == code, (rid, capsys.readouterr())
    assert time.monotonic() - t0 < 20                       # a FIFO never hangs
    cap = capsys.readouterr()
    text = cap.out + cap.err
    assert msg in text, (rid, text)
    assert "Traceback" not in text
    if key is not None and case not in ("missing", "env-missing", "directory"):
        assert str(key) in cap.err, (rid, cap.err)          # the message names the key file
    if out.exists():
        assert out.read_text() == "keep me\n"               # never overwritten
    if key is not None and key.is_file() and not key.is_symlink():
        secret = key.read_text().split()[-1] if key.read_text().strip() else "\0"
        assert len(secret) < 64 or secret not in text      # never a key byte
