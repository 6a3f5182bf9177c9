"""Progress bars on stderr (one implementation: tqdm) and the live figures of a run.

    bar = bar_for(n_cases, initial=done, unit="case")     # a sweep: bar.update(k); bar.close()

    live = LiveTelemetry(target)       # reads the batches the client is recording
    bar = RunProgress(expected_samples)
    while running: live.poll(); bar.update(live.running, live.rms_pct, state)
    bar.close()

The live tracking error is the RMS of seed 001 eq. 15 (act0.target vs act0.disp) over the
RUNNING samples received so far.
"""
from __future__ import annotations

import math
import sys
import time

RUNNING = 3


def bar_for(total: int, *, initial: int = 0, unit: str = "it", enabled: bool = True,
            stream=None, mininterval: float = 0.25):
    """A tqdm bar on stderr (disabled: every call is a no-op).  On a non-terminal stream
    (a log file) it redraws at most every 2 s."""
    from tqdm import tqdm
    s = stream or sys.stderr
    tty = hasattr(s, "isatty") and s.isatty()
    return tqdm(total=total, initial=initial, unit=unit, file=s, disable=not enabled,
                mininterval=mininterval if tty else 2.0, dynamic_ncols=tty, leave=True,
                ascii=not tty)


class LiveTelemetry:
    """Running sums over the RUNNING samples the Target client has recorded so far
    (batches are read, not taken: the final Recording is unaffected)."""

    def __init__(self, target):
        from . import channels
        self.t = target
        self.k = 0
        self.running = 0
        self.samples = 0
        self.se = 0.0   # sum (x_d - x_m)^2
        self.sd = 0.0   # sum x_d^2
        self.last = None
        self._state = channels.index("state")
        self._tgt = channels.index("act0.target")
        self._disp = channels.index("act0.disp")

    def poll(self) -> None:
        import numpy as np
        with self.t._cv:                        # the client's recording buffer (same package)
            rec = self.t._rec
            new = rec[self.k:] if rec is not None else []
            self.k += len(new)
        for b in new:
            first, ns, nc, raw = b
            a = np.frombuffer(raw, dtype=">f8").reshape(ns, nc)
            self.samples += ns
            st, tg, ds = self._columns(b, nc)
            if ds is None:
                continue
            r = a[a[:, st] == RUNNING]
            self.running += len(r)
            if len(r):
                e = r[:, tg] - r[:, ds]
                self.se += float(e @ e)
                self.sd += float(r[:, tg] @ r[:, tg])
            self.last = a[-1]

    def _columns(self, b, nc):
        """Columns of state, act0.target, act0.disp in batch b (its channel table)."""
        tab = self.t.table(b.table_id) if getattr(b, "table_id", None) is not None else None
        if tab is not None:
            names = tab.names
            if "act0.disp" not in names or "act0.target" not in names:
                return None, None, None
            return names.index("state"), names.index("act0.target"), names.index("act0.disp")
        if nc <= max(self._state, self._tgt, self._disp):
            return None, None, None
        return self._state, self._tgt, self._disp   # the whole table's positions (t, tick, state, fault, act0.*)

    @property
    def rms_pct(self) -> float:
        return 100.0 * math.sqrt(self.se / self.sd) if self.sd > 0 else float("nan")


class RunProgress:
    """RUNNING samples received / expected, elapsed time, live RMS and the target state."""

    def __init__(self, expected: int, stream=None, every: float = 0.25):
        self.bar = bar_for(max(1, int(expected)), unit="samples", stream=stream, mininterval=every)
        self.every = every
        self.t_last = 0.0

    def update(self, received: int, rms_pct: float = float("nan"), state: str = "",
               force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self.t_last < self.every:
            return
        self.t_last = now
        self.bar.n = min(int(received), self.bar.total)
        rms = "-" if math.isnan(rms_pct) else f"{rms_pct:.2f}"
        self.bar.set_postfix_str(f"RMS {rms} % {state}", refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()
