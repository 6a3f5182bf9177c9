"""Commands under a flood (issue 13 item 9): junk datagrams on the command channel while
a keyed target runs a test.  The junk is dropped before any costly work, HOLD takes the
urgent path, and telemetry keeps 0 lost.

make test runs 5 s at the issue's rate (50 000 datagrams/s); RTHS_FLOOD_FULL=1 (make
bench) the issue's 1M in 20 s.  The numbers go to stdout (JSON) and docs/faults.md;
time is not asserted (a shared VM): every HOLD and PING must be acknowledged (within
1 s), telemetry must lose nothing, and the flood must have been taken by the target
(its reject counters moved)."""
from __future__ import annotations

import json
import os

from rths.schema import actuator_only_blob

from flood import measure
from privnet import KEY  # noqa: E402

URL = "udpm://239.255.76.67:7667?ttl=0"


def _blob(duration):
    b = actuator_only_blob(4096.0, duration, 0.01, [0.001], stroke=0.1, v_max=1.0, overrun_budget=10 ** 9)
    return b


def test_hold_is_acknowledged_under_a_command_flood(target_proc):
    full = os.environ.get("RTHS_FLOOD_FULL") == "1"
    seconds, n = (20.0, 1_000_000) if full else (5.0, 250_000)
    target_proc()
    r = measure(URL, KEY, _blob(seconds + 30), seconds=seconds, n=n,
                holds=100 if full else 40, pings=10)
    print("\nFLOOD " + json.dumps(r))
    assert r["sent"] == n
    assert r["holds_acked"] == r["holds"], r
    assert r["pings_acked"] == r["pings"], r
    assert r["telemetry_lost"] == 0 and r["telem_dropped"] == 0, r
    assert r["rejected"] > 0 and r["unanswered"] > 0, r      # the junk reached the target
    assert r["urgent_commands"] >= r["holds"], r
