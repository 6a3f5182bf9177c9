"""No replay across target restarts (issue 13 item 2, docs/security.md "Boot binding").

An eavesdropper inside the private namespace captures a whole keyed session - the
config chunk, LOAD, ARM, START and the client's keep-alive pings of a short run (a few
seconds, well inside the 60 s counter window) - then rths-target is restarted with the
same key and the capture is replayed in order.  Every replayed message must be refused
with 808 (signed for an earlier boot), and nothing may change: the target stays IDLE with
no configuration active or staged.  Before the boot binding this session staged, loaded,
armed and ran again.
"""
from __future__ import annotations

import struct
import threading
import time

import lcm

from rths.schema import actuator_only_blob
from rths.link import Target

from privnet import KEY  # noqa: E402  the session key

URL = "udpm://239.255.76.67:7667?ttl=0"
RATE = 4096.0
E_STALE_BOOT = 808
CAPTURED = ("RTHS_CONFIG", "RTHS_COMMAND", "RTHS_GAINS")


def blob(duration=1.0) -> bytes:
    b = actuator_only_blob(RATE, duration, 0.01, [0.001], stroke=0.1, v_max=1.0, overrun_budget=10 ** 9)
    return b


class Capture:
    """A passive listener on the multicast group: every state-changing message, in order."""

    def __init__(self):
        self.lc = lcm.LCM(URL)
        self.msgs: list[tuple[str, bytes]] = []
        self.subs = [self.lc.subscribe(ch, self._on) for ch in CAPTURED]
        self.stop = threading.Event()
        self.th = threading.Thread(target=self._pump, daemon=True)
        self.th.start()

    def _on(self, ch, data):
        self.msgs.append((ch, bytes(data)))

    def _pump(self):
        while not self.stop.is_set():
            self.lc.handle_timeout(20)

    def close(self):
        self.stop.set()
        self.th.join(2.0)
        for s in self.subs:
            self.lc.unsubscribe(s)


def test_captured_session_replayed_after_a_restart_is_refused_every_message(target_proc):
    tp = target_proc()
    cap = Capture()
    t0 = time.monotonic()
    with Target(URL, key=KEY) as t:
        boot0 = t.status(timeout=3.0).boot_id
        t.upload(blob())
        t.load()
        t.arm_and_start()
        st = t.wait_state("DONE", timeout=15.0)          # keep-alive pings go out meanwhile
        assert st.state_name == "DONE"
    time.sleep(0.3)
    cap.close()
    captured = list(cap.msgs)
    kinds = {struct.unpack_from(">i", d, 16)[0] for ch, d in captured if ch == "RTHS_COMMAND"}
    assert {1, 2, 3} <= kinds, kinds                    # LOAD, ARM, START (+ pings: 100)
    assert any(ch == "RTHS_CONFIG" for ch, _ in captured)
    assert time.monotonic() - t0 < 60.0                 # inside the counter window
    assert tp.stop() == 0

    tp2 = target_proc()
    with Target(URL, key=KEY) as obs:
        st = obs.status(timeout=3.0)
        assert st.boot_id != boot0 and st.boot_id > 0
        assert st.state_name == "IDLE" and st.config_id == 0
        for ch, data in captured:
            req = struct.unpack_from(">q", data, 8)[0]
            ans = obs.send_raw(ch, data, req, timeout=1.0)
            assert ans is not None, (ch, req)
            assert ans.code == E_STALE_BOOT, (ch, ans)
            assert "another boot" in ans.message
            st = obs.status()
            assert (st.state_name, st.config_id, st.staged_id) == ("IDLE", 0, 0), (ch, st)
        st = obs.status()
        assert st.boot_rejected == len(captured)
        assert st.replay_rejected == 0 and st.auth_rejected == 0
        # the key holder itself still works on the new boot (it signs the new boot id)
        assert obs.ping().ok
    assert tp2.stop() == 0
    assert KEY.read_text().split()[-1] not in tp2.output   # no key byte in the log
