"""make demo: screenshots of the control room during the demo run (tests/scripts/demo.sh).

    python tests/demo/monitor_shots.py OUT_DIR VIEWER_URL OPERATOR_URL LCM_URL

Opens the viewer and the operator page in headless Debian Chromium, waits for the run
(RUNNING), writes OUT_DIR/monitor-viewer.png and monitor-operator.png 6 s into it and
monitor-end.png once the run has ended (DONE/HOLD/ABORTED).  Never commands anything."""
from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "host"))
import browser  # noqa: E402


def main(out, viewer, operator, url):
    why = browser.available()
    if why:
        print(f"monitor screenshots skipped: {why}", file=sys.stderr)
        return 0
    from rths.link import Target
    out = Path(out)
    t = Target(url, keepalive=False)
    b = browser.Browser()
    try:
        b.open("viewer", viewer)
        b.open("operator", operator)
        st = t.wait_state("RUNNING", "DONE", "HOLD", "ABORTED", timeout=120)
        t0 = time.monotonic()                  # 6 s into the run (or its end, if sooner)
        while st.state_name == "RUNNING" and time.monotonic() - t0 < 6.0:
            st = t.status(timeout=2.0)
        time.sleep(0.5)
        for k in ("viewer", "operator"):
            print(f"wrote {b.shot(k, out / f'monitor-{k}.png')}")
        t.wait_state("DONE", "HOLD", "ABORTED", timeout=300)
        time.sleep(1.5)
        print(f"wrote {b.shot('viewer', out / 'monitor-end.png')}")
    finally:
        b.close()
        t.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:5]))
