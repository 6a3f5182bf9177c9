"""Authentication of state-changing messages (docs/security.md), rths-target over LCM
in the private network namespace of conftest.py.

Every rejected message must be answered with its code (804 authentication, 805
replay/reorder) and change nothing: state, active config id, staged config id and
the upload in progress are compared before and after.  Each rejection also raises a
fault event carrying the reason."""
from __future__ import annotations

import os
import re
import struct
import time

import pytest

from rths import keys
from rths.schema import actuator_only_blob
from rths.link import Target
from rths.link.auth import WINDOW_US, Signer, mac, unsigned

URL = "udpm://239.255.76.67:7667?ttl=0"
E_AUTH, E_REPLAY = 804, 805
RATE = 4096.0
EXIT_KEY_REFUSED = 3          # rths-target: key file refused
RESTART_BEHIND_S = 30.0       # a restarted host's clock this far behind: inside the 60 s window
STALE_BEHIND_S = 120.0        # ... this far: outside it


def blob(duration=0.25, init=0.001) -> bytes:
    # stroke +-0.1 m, 1 m/s; tolerate deadline misses on this VM
    return actuator_only_blob(RATE, duration, 0.01, [init], stroke=0.1, v_max=1.0,
                              overrun_budget=10 ** 9)


def header_crc(b: bytes) -> int:
    return struct.unpack_from("<I", b, 16)[0]


def snapshot(t: Target) -> tuple:
    st = t.status()
    return st.state_name, st.config_id, st.staged_id, st.upload_id


def chunk_message(t: Target, b: bytes, upload_id: int = 77):
    """Single-chunk upload of blob b as a message object with an awaited request id."""
    import zlib
    m = t.msg.config_chunk()
    m.request_id = t._next_id()
    m.upload_id, m.index, m.count, m.chunk_size = upload_id, 0, 1, len(b)
    m.total_len = len(b)
    crc = zlib.crc32(b)
    m.blob_crc = m.chunk_crc = crc - (1 << 32) if crc & 0x80000000 else crc
    m.n, m.data = len(b), b
    return m


@pytest.fixture
def keyfile(tmp_path):
    p = tmp_path / "link.key"
    kid, key = keys.new_key(p)
    return p, kid, key


@pytest.fixture
def alink(netns, target_proc, keyfile):
    """(target started with --key, signing client, key id, key), config A loaded."""
    path, kid, key = keyfile
    tp = target_proc("--key", str(path))
    t = Target(URL, key=path)
    try:
        t.status(timeout=3.0)
        yield tp, t, kid, key
    finally:
        t.close()


def configured(t: Target) -> bytes:
    a = blob(duration=0.25)
    t.upload(a)
    t.load()
    assert snapshot(t) == ("CONFIGURED", header_crc(a), 0, 0)
    return a


def test_authenticated_run_works_and_status_says_so(alink):
    tp, t, kid, _ = alink
    st = t.status()
    assert st.auth_enabled and st.auth_key_id == kid
    assert "authentication on" in tp.output
    # warm-up: liblcm allocates once per channel on its first message (test_link_run.py)
    t.ping()
    t.gains("comp_tau", [0.0])
    a = configured(t)
    heap0 = t.status().heap_calls
    t.start_recording()
    t.arm_and_start()
    rec = t.record(timeout=15.0)
    st = t.status()
    assert st.heap_calls == heap0     # checking MACs allocates nothing
    # 0.25 s at 4096 Hz = 1024 RUNNING ticks
    assert st.state_name == "DONE" and st.run_tick == 1024 and st.config_id == header_crc(a)
    assert rec.lost == 0
    assert st.auth_rejected == 0 and st.replay_rejected == 0


def _forge(t: Target, case: str, m, ch: str, kid: int, key: bytes) -> bytes:
    if case == "unauthenticated":
        return unsigned(m)
    if case == "forged_mac":
        d = bytearray(t.signer.sign(ch, m))
        d[-1] ^= 0x01
        return bytes(d)
    if case == "tampered_payload":      # a valid MAC over other content
        d = bytearray(t.signer.sign(ch, m))
        d[17] ^= 0x01                   # first byte after fingerprint + request_id
        return bytes(d)
    if case == "wrong_key":
        return Signer(os.urandom(32), kid).sign(ch, m)
    if case == "wrong_key_id":
        return Signer(key, (kid % 0xFFFFFFFF) + 1).sign(ch, m)
    if case == "truncated_mac":
        return t.signer.sign(ch, m)[:-1]
    if case == "other_channel":         # signed for another channel name
        enc = t.signer.sign(ch, m)
        return enc[:-32] + mac(key, kid, m.auth_seq, ch + "X", enc)
    raise AssertionError(case)


CASES = ["unauthenticated", "forged_mac", "tampered_payload", "wrong_key", "wrong_key_id",
         "truncated_mac", "other_channel"]
REASON = {"unauthenticated": "unauthenticated", "wrong_key_id": "key id",
          "truncated_mac": "", "forged_mac": "MAC mismatch",
          "tampered_payload": "MAC mismatch", "wrong_key": "MAC mismatch",
          "other_channel": "MAC mismatch"}


def test_bad_messages_are_rejected_with_804_and_change_nothing(alink):
    tp, t, kid, key = alink
    configured(t)
    before = snapshot(t)
    b = blob(duration=0.5, init=0.002)
    for case in CASES:
        # ARM would move the actuator; a chunk would stage blob b
        m = t.command_message("arm")
        a = t.send_raw("RTHS_COMMAND", _forge(t, case, m, "RTHS_COMMAND", kid, key), m.request_id)
        assert a is not None and a.code == E_AUTH, (case, a)
        assert REASON[case] in a.message, (case, a.message)
        m = chunk_message(t, b)
        c = t.send_raw("RTHS_CONFIG", _forge(t, case, m, "RTHS_CONFIG", kid, key), m.request_id)
        assert c is not None and c.code == E_AUTH and not c.complete, (case, c)
        m = t.msg.gains()
        m.request_id, m.kind, m.actuator, m.n, m.values = t._next_id(), 1, 0, 1, [0.001]
        g = t.send_raw("RTHS_GAINS", _forge(t, case, m, "RTHS_GAINS", kid, key), m.request_id)
        assert g is not None and g.code == E_AUTH, (case, g)
        assert snapshot(t) == before, case
    st = t.status()
    assert st.auth_rejected == 3 * len(CASES) and st.replay_rejected == 0
    faults = [f for f in t.faults if f.fault == E_AUTH]
    # fault events are rate limited (one per 0.5 s, flood defence, docs/faults.md): each
    # names the channel, the reason and how many were rejected since the last one
    assert 1 <= len(faults) <= 3 * len(CASES)
    assert all(" message rejected: " in f.message for f in faults)
    counts = [int(re.search(r"\((\d+) rejected since", f.message).group(1)) if "since" in f.message else 1
              for f in faults]
    assert sum(counts) <= 3 * len(CASES)
    assert all(b.received_at - a.received_at > 0.3 for a, b in zip(faults, faults[1:]))
    # the authentic client still works afterwards
    assert t.ping().ok


def test_replayed_load_and_chunk_are_rejected_with_805(alink):
    tp, t, kid, key = alink
    a, b = blob(duration=0.25), blob(duration=0.5, init=0.002)
    t.upload(a)
    m = t.command_message("load")
    load_bytes = t.signer.sign("RTHS_COMMAND", m)
    assert t.send_raw("RTHS_COMMAND", load_bytes, m.request_id).code == 0
    m = chunk_message(t, b, upload_id=1234)
    chunk_bytes = t.signer.sign("RTHS_CONFIG", m)
    c = t.send_raw("RTHS_CONFIG", chunk_bytes, m.request_id)
    assert c.code == 0 and c.complete
    before = snapshot(t)
    assert before == ("CONFIGURED", header_crc(a), header_crc(b), 0)
    # the same LOAD again would swap b in: refused, same counter
    r = t.send_raw("RTHS_COMMAND", load_bytes, struct.unpack_from(">q", load_bytes, 8)[0])
    assert r.code == E_REPLAY and "behind" in r.message   # the chunk came later
    assert snapshot(t) == before
    t.load()                                   # a fresh LOAD: b active
    before = snapshot(t)
    assert before == ("CONFIGURED", header_crc(b), 0, 0)
    r = t.send_raw("RTHS_CONFIG", chunk_bytes, struct.unpack_from(">q", chunk_bytes, 8)[0])
    assert r.code == E_REPLAY                  # would re-stage b
    assert snapshot(t) == before
    st = t.status()
    assert st.replay_rejected == 2 and st.auth_rejected == 0
    assert sum(f.fault == E_REPLAY for f in t.faults) >= 1   # events rate limited to one per 0.5 s


def test_reordered_message_is_rejected_with_805(alink):
    tp, t, kid, key = alink
    configured(t)
    before = snapshot(t)
    m1 = t.command_message("arm")
    first = t.signer.sign("RTHS_COMMAND", m1)          # counter n
    m2 = t.command_message("ping")
    second = t.signer.sign("RTHS_COMMAND", m2)         # counter n + k
    assert t.send_raw("RTHS_COMMAND", second, m2.request_id).code == 0
    r = t.send_raw("RTHS_COMMAND", first, m1.request_id)
    assert r.code == E_REPLAY and "behind" in r.message
    assert snapshot(t) == before


def test_host_restart_within_the_window_is_accepted_stale_one_is_not(alink, keyfile):
    tp, t, kid, key = alink
    configured(t)
    sender = t.signer.sender
    t.close()
    # the same host restarted: same sender id, its clock has moved on
    with Target(URL, key=Signer(key, kid, sender=sender)) as t2:
        assert t2.ping().ok
    # a new session (new sender id) whose clock is 30 s behind: inside the window
    now = lambda: time.time_ns() // 1000  # noqa: E731
    behind = Signer(key, kid, clock=lambda: now() - int(RESTART_BEHIND_S * 1e6))
    with Target(URL, key=behind) as t3:
        assert t3.ping().ok
        assert t3.arm().ok                    # state-changing: accepted
    # a new session 120 s behind (e.g. a message captured two minutes ago): refused
    stale = Signer(key, kid, clock=lambda: now() - int(STALE_BEHIND_S * 1e6))
    with Target(URL, key=stale) as t4:
        before = snapshot(t4)
        a = t4.request("arm", check=False)
        assert a.code == E_REPLAY and "window" in a.message
        assert snapshot(t4) == before
    assert STALE_BEHIND_S * 1e6 > WINDOW_US > RESTART_BEHIND_S * 1e6


def test_unauthenticated_client_is_refused_by_a_keyed_target(alink):
    tp, t, kid, key = alink
    configured(t)
    with Target(URL) as plain:
        before = snapshot(plain)
        a = plain.request("arm", check=False)
        assert a.code == E_AUTH
        with pytest.raises(Exception) as e:
            plain.upload(blob(duration=0.5))
        assert getattr(e.value, "code", None) == E_AUTH
        assert snapshot(plain) == before


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604])
def test_key_file_readable_by_others_is_refused(target_proc, keyfile, mode):
    path, _, _ = keyfile
    os.chmod(path, mode)
    tp = target_proc("--key", str(path))
    assert tp.p.wait(timeout=5) == EXIT_KEY_REFUSED
    assert f"mode {mode:04o}" in tp.output and "refused" in tp.output
    with pytest.raises(keys.KeyFileError):
        keys.load_key(path)


def test_key_file_missing_or_malformed_is_refused(target_proc, tmp_path):
    bad = tmp_path / "bad.key"
    bad.write_text("rths-key-v1 5 abcd\n")
    os.chmod(bad, 0o600)
    tp = target_proc("--key", str(bad))
    assert tp.p.wait(timeout=5) == EXIT_KEY_REFUSED and "not a key file" in tp.output
    tp = target_proc("--key", str(tmp_path / "none.key"))
    assert tp.p.wait(timeout=5) == EXIT_KEY_REFUSED and "cannot open" in tp.output


def test_without_key_the_target_says_unauthenticated(plain_link):
    tp, t = plain_link
    st = t.status()
    assert not st.auth_enabled and st.auth_key_id == 0
    assert "UNAUTHENTICATED" in tp.output
    assert t.ping().ok


def test_key_cli_new_and_install(tmp_path, capsys):
    from rths.cli import main
    p = tmp_path / "k"
    assert main(["key", "new", str(p), "--id", "42"]) == 0
    assert (os.stat(p).st_mode & 0o777) == 0o600
    kid, key = keys.load_key(p)
    assert kid == 42 and len(key) == 32
    assert main(["key", "new", str(p)]) == 2          # never overwrites silently
    assert main(["key", "install", str(p), "--target-dir", str(tmp_path / "etc")]) == 0
    dest = tmp_path / "etc" / keys.INSTALL_NAME
    assert (os.stat(dest).st_mode & 0o777) == 0o600 and keys.load_key(dest) == (42, key)
    out = capsys.readouterr().out
    assert key.hex() not in out                       # the secret is never printed
