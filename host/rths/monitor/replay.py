"""`rths replay LOG`: publish an lcm-logger log again, with its timing, without ever
re-commanding a target.

The request channels (host -> target: RTHS_COMMAND, RTHS_CONFIG, RTHS_GAINS) are dropped
unless asked for (--with-commands): a log of a run holds the ARM and START of that run,
and a target listening on the replay's bus must stay as it is.  Everything else
(telemetry, status, faults, channel tables, acknowledgements) is published byte for byte,
so `rths record` (or the monitor, lcm-spy) sees the run as it was.
"""
from __future__ import annotations

import time
from pathlib import Path

REQUEST_CHANNELS = ("RTHS_COMMAND", "RTHS_CONFIG", "RTHS_GAINS")


class ReplayError(RuntimeError):
    pass


def replay(log, url: str, *, speed: float = 1.0, with_commands: bool = False, channels=None,
           quiet: bool = True) -> dict:
    """Publish the events of `log` on `url`; returns counts {events, published, dropped,
    dropped_by_channel, seconds}.  speed: time scale (0: as fast as possible)."""
    import lcm
    p = Path(log)
    if not p.is_file():
        raise ReplayError(f"{log}: no such log file")
    if speed < 0:
        raise ReplayError("--speed must be >= 0")
    try:
        ev_log = lcm.EventLog(str(p), "r")
    except (IOError, OSError, ValueError) as e:
        raise ReplayError(f"{log}: not an LCM log ({e})") from None
    only = set(channels or [])
    lc = lcm.LCM(url)
    n = pub = 0
    dropped: dict[str, int] = {}
    t_wall0 = time.monotonic()
    ts0 = None
    try:
        for ev in ev_log:
            n += 1
            ch = ev.channel
            if (ch in REQUEST_CHANNELS and not with_commands) or (only and ch not in only):
                dropped[ch] = dropped.get(ch, 0) + 1
                continue
            if ts0 is None:
                ts0 = ev.timestamp
            if speed > 0:
                due = t_wall0 + (ev.timestamp - ts0) * 1e-6 / speed
                d = due - time.monotonic()
                if d > 0:
                    time.sleep(d)
            lc.publish(ch, ev.data)
            pub += 1
            if not quiet and pub % 1000 == 0:
                print(f"rths replay: {pub} messages", flush=True)
    finally:
        ev_log.close()
    return {"events": n, "published": pub, "dropped": sum(dropped.values()),
            "dropped_by_channel": dropped, "seconds": time.monotonic() - t_wall0}
