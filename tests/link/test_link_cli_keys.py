"""The CLI operates a keyed target (issue 13 items 1 and 8): every state-changing
subcommand signs with the key of --key / $RTHS_KEY / the per-user default, works against
a keyed rths-target, and fails clearly (exit 1, code 804, the message naming the key it
used, or saying it had none) with a wrong key; bad key files are refused before anything
is sent (exit 2, the message names the file, never a key byte); an unauthenticated
target is reported by every command and by `rths status`."""
from __future__ import annotations

import os
import time

import pytest

from rths import keys
from rths.schema import actuator_only_blob
from rths.cli import main

from privnet import KEY  # noqa: E402  the session key (the target's)

URL = "udpm://239.255.76.67:7667?ttl=0"
RATE = 4096.0
LINK = ["--lcm-url", URL, "--timeout", "3"]


def _blob(tmp_path, duration=30.0):
    b = actuator_only_blob(RATE, duration, 0.01, [0.001], stroke=0.1, v_max=1.0, overrun_budget=10 ** 9)
    p = tmp_path / "t.blob"
    p.write_bytes(b)
    return p


# every state-changing subcommand, in an order the run-state machine accepts
SEQUENCE = [["load"], ["arm"], ["disarm"], ["arm"], ["start"], ["stop"], ["reset"], ["arm"],
            ["hold"], ["reset"], ["start", "--arm"], ["abort"], ["reset"]]


def _state(capsys):
    assert main(["status", "--json", *LINK]) == 0
    import json
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_every_state_changing_subcommand_works_keyed_and_fails_with_a_wrong_key(
        target_proc, tmp_path, capsys, monkeypatch):
    target_proc()                                   # --key KEY (conftest)
    b = _blob(tmp_path)
    assert os.environ["RTHS_KEY"] == str(KEY)      # found through $RTHS_KEY
    assert main(["upload", str(b), *LINK]) == 0
    assert "uploaded" in capsys.readouterr().out
    for cmd in SEQUENCE:
        assert main([*cmd, *LINK]) == 0, cmd
        out = capsys.readouterr()
        assert "code 0" in out.out and "UNAUTHENTICATED" not in out.err, (cmd, out)
        if cmd == ["hold"]:
            time.sleep(0.3)
    st = _state(capsys)
    assert st["state_name"] == "CONFIGURED" and st["auth_enabled"] and st["auth_rejected"] == 0
    assert st["urgent_commands"] >= 2               # HOLD and ABORT took the urgent path

    # a wrong key (explicit --key wins over $RTHS_KEY): every command refused with 804,
    # the message names the key file it used; nothing changes
    other = tmp_path / "other.key"
    keys.new_key(other)
    for cmd in [["upload", str(b)], *SEQUENCE[:6]]:
        assert main([*cmd, *LINK, "--key", str(other)]) == 1, cmd
        err = capsys.readouterr().err
        assert "804" in err and str(other) in err, (cmd, err)
        assert other.read_text().split()[-1] not in err             # never a key byte
    # no key at all: refused, and the message says so
    monkeypatch.delenv("RTHS_KEY")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "cfg"))  # no per-user default
    assert main(["arm", *LINK]) == 1
    err = capsys.readouterr().err
    assert "requires a key" in err and "had no key" in err and "804" in err
    # the per-user default is found when present
    d = tmp_path / "cfg" / "rths"
    d.mkdir(parents=True, mode=0o700)
    fd = os.open(d / "link.key", os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    os.write(fd, KEY.read_bytes())
    os.close(fd)
    assert main(["arm", *LINK]) == 0
    assert main(["disarm", *LINK]) == 0
    capsys.readouterr()
    monkeypatch.setenv("RTHS_KEY", str(KEY))
    st = _state(capsys)
    assert st["state_name"] == "CONFIGURED" and st["auth_rejected"] == 8


@pytest.mark.parametrize("case", ["mode_0644", "fifo", "world_writable_folder", "missing",
                                  "malformed", "symlink"])
def test_bad_key_files_are_refused_before_anything_is_sent(target_proc, tmp_path, capsys, case):
    """Exit 2, the message names the key file, no key byte; a FIFO does not hang."""
    target_proc()
    d = tmp_path / "k"
    d.mkdir(mode=0o700)
    p = d / "link.key"
    if case == "fifo":
        os.mkfifo(p, 0o600)
    elif case == "missing":
        pass
    elif case == "malformed":
        p.write_text("rths-key-v1 5 abcd\n")
        os.chmod(p, 0o600)
    elif case == "symlink":
        os.symlink(KEY, p)
    else:
        keys.new_key(p)
        if case == "mode_0644":
            os.chmod(p, 0o644)
        else:
            os.chmod(d, 0o777)
    t0 = time.monotonic()
    assert main(["arm", *LINK, "--key", str(p)]) == 2
    assert time.monotonic() - t0 < 5.0
    err = capsys.readouterr().err
    assert "key file refused" in err and str(p) in err, err
    want = {"mode_0644": "mode 0644", "fifo": "not a regular file", "world_writable_folder":
            "can write there", "missing": "cannot read", "malformed": "not a key file",
            "symlink": "not a regular file"}[case]
    assert want in err, err
    assert KEY.read_text().split()[-1] not in err
    assert _state(capsys)["auth_rejected"] == 0      # nothing reached the target


def test_unkeyed_target_is_reported_at_start_and_by_status(target_proc, capsys):
    tp = target_proc(key=None)
    assert main(["status", *LINK]) == 0
    out = capsys.readouterr()
    assert "auth: UNAUTHENTICATED" in out.out
    assert "WARNING: the target runs UNAUTHENTICATED" in out.err
    assert "UNAUTHENTICATED" in tp.output
