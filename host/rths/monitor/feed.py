"""Server-side decimation of the telemetry for the monitor page.

The target sends every tick's sample (4096 Hz at most) in batches of up to 64.  The page
gets the samples whose sequence number is a multiple of `factor` (factor = round(rate /
display_hz): at 4096 Hz and the default 128 Hz display rate, every 32nd sample), so the
newest point shown is never more than one decimation interval (factor - 1 samples,
7.6 ms at 4096 Hz) behind the newest sample received.  Running indices (NPE, RMS of the
tracking error) and the loss count use every sample, not the decimated ones.

Batches are taken on the link's receive thread (bytes copied, nothing else) and
processed with numpy when the server pushes (10 Hz): a few vector operations per batch.
"""
from __future__ import annotations

import math
import threading
from collections import deque

import numpy as np

RUNNING = 3
TELEM_HEADER = 24   # bytes before the doubles of a telemetry message (rths.link.client)
DEFAULT_DISPLAY_HZ = 128.0


class Feed:
    """Decimated series and running figures of one target's telemetry.

    take(first, ns, nc, data, table_id) is the link listener (receive thread); drain()
    returns what arrived since the last call as a message for the page."""

    def __init__(self, table_of, display_hz: float = DEFAULT_DISPLAY_HZ, rate_hz: float = 4096.0,
                 max_pending: int = 4096):
        self.table_of = table_of           # table_id -> ChannelTable or None
        self.display_hz = float(display_hz)
        self.set_rate(rate_hz)
        self._q: deque = deque(maxlen=max_pending)
        self._lock = threading.Lock()
        self.reset()

    def set_rate(self, rate_hz: float) -> None:
        self.rate_hz = float(rate_hz) if rate_hz and rate_hz > 0 else 4096.0
        self.factor = max(1, int(round(self.rate_hz / self.display_hz)))

    def reset(self) -> None:
        """Forget the running figures (a new run)."""
        self.max_e = self.max_d = 0.0
        self.se = self.sd = 0.0
        self.n_running = 0
        self.samples = 0
        self.lost = 0
        self.next_seq = None
        self.last = None          # newest sample received: dict name -> value, with 'seq'
        self.last_shown = None    # newest decimated sample sent
        self.names = ()
        self.units = ()
        self.dropped_batches = 0  # batches whose channel table was unknown
        self.run_seen = False

    # ---- receive thread ----
    def take(self, first, ns, nc, data, table_id) -> None:
        self._q.append((first, ns, nc, bytes(data[TELEM_HEADER:TELEM_HEADER + 8 * ns * nc]), table_id))

    # ---- server loop ----
    def drain(self) -> dict | None:
        """Process the batches received since the last call; the page's message (None when
        nothing arrived)."""
        with self._lock:
            batches = []
            while self._q:
                batches.append(self._q.popleft())
            if not batches:
                return None
            batches.sort(key=lambda b: b[0])
            seqs, cols, names, units = [], {}, None, None
            for first, ns, nc, raw, tid in batches:
                tab = self.table_of(tid)
                if tab is None or len(tab.names) != nc:
                    self.dropped_batches += 1
                    continue
                a = np.frombuffer(raw, dtype=">f8").reshape(ns, nc)
                seq = np.arange(first, first + ns, dtype=np.int64)
                if self.next_seq is not None and first > self.next_seq:
                    self.lost += int(first - self.next_seq)
                if self.next_seq is not None and first + ns <= self.next_seq:
                    continue                                   # a duplicate
                if self.next_seq is not None and first < self.next_seq:
                    keep = seq >= self.next_seq
                    a, seq = a[keep], seq[keep]
                self.next_seq = int(seq[-1]) + 1
                self.samples += len(seq)
                self._running(tab.names, a)
                pick = seq % self.factor == 0
                if names is not None and names != tab.names:
                    seqs, cols = [], {}                        # a new layout (LOAD): start over
                names, units = tab.names, tab.units
                seqs.append(seq[pick])
                for j, name in enumerate(tab.names):
                    cols.setdefault(name, []).append(a[pick, j])
                self.last = dict(zip(tab.names, (float(v) for v in a[-1])))
                self.last["seq"] = int(seq[-1])
            if names is None:
                return None
            self.names, self.units = names, units
            seq = np.concatenate(seqs) if seqs else np.zeros(0, np.int64)
            series = {k: np.concatenate(v).tolist() for k, v in cols.items() if k in names}
            if len(seq):
                self.last_shown = {"seq": int(seq[-1]), **{k: v[-1] for k, v in series.items()}}
            return {"type": "data", "seq": seq.tolist(), "series": series,
                    "names": list(names), "units": list(units), "figures": self.figures()}

    def _running(self, names, a) -> None:
        try:
            st, xd, xm = names.index("state"), names.index("act0.target"), names.index("act0.disp")
        except ValueError:
            return
        r = a[a[:, st] == RUNNING]
        if not len(r):
            return
        if not self.run_seen:
            self.run_seen = True
        e = r[:, xd] - r[:, xm]
        self.n_running += len(r)
        self.se += float(e @ e)
        self.sd += float(r[:, xd] @ r[:, xd])
        self.max_e = max(self.max_e, float(np.max(np.abs(e))))
        self.max_d = max(self.max_d, float(np.max(np.abs(r[:, xd]))))

    def figures(self) -> dict:
        """Running NPE and RMS of the tracking error (act0, RUNNING samples, every sample;
        seed 001 eqs. 14-15, rths.indices), samples received and lost."""
        npe = 100.0 * self.max_e / self.max_d if self.max_d > 0 else None
        rms = 100.0 * math.sqrt(self.se / self.sd) if self.sd > 0 else None
        return {"npe_pct": npe, "rms_pct": rms, "running_samples": self.n_running,
                "samples": self.samples, "samples_lost": self.lost, "factor": self.factor,
                "display_hz": self.rate_hz / self.factor, "rate_hz": self.rate_hz,
                "last_seq": self.last["seq"] if self.last else None}
