"""The control-room commands: `rths monitor`, `rths spy`, `rths replay` (register(sub)
adds them to the rths parser)."""
from __future__ import annotations

import sys

DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
EPILOG = "exit codes: 0 ok, 1 failed, 2 usage or invalid input, 3 target timeout"


def _cmd_monitor(a):
    import asyncio
    import secrets
    from ..link import Target
    from .server import Monitor, describe_test, serve
    if a.display_hz <= 0 or a.display_hz > 4096:
        print("rths monitor: --display-hz must be in (0, 4096]", file=sys.stderr)
        return 2
    test = describe_test(a.test) if a.test else None
    viewer = a.viewer_token or secrets.token_urlsafe(12)
    operator = a.operator_token or secrets.token_urlsafe(18)
    if viewer == operator:
        print("rths monitor: the viewer and operator tokens must differ", file=sys.stderr)
        return 2
    from ..keys import find_key, load_key
    from ..link.auth import Signer
    path, source = find_key(a.key)          # --key, $RTHS_KEY, ~/.config/rths/link.key (as every rths command)
    signer = None
    if path is not None:
        kid, key = load_key(path)           # KeyFileError (exit 2) names the file
        signer = Signer(key, kid)
        print(f"rths monitor: the operator's commands are signed with {path} (from {source}, key id {kid})",
              file=sys.stderr)
    t = Target(a.lcm_url, key=signer, keepalive=False)
    try:
        try:
            st = t.status(timeout=a.timeout)
            print(f"rths monitor: target {st.state_name} at {st.rate_hz:g} Hz on {a.lcm_url}"
                  + ("" if st.auth_enabled else " (UNAUTHENTICATED target)"), file=sys.stderr)
        except Exception:  # noqa: BLE001 -- the page shows "no heartbeat"; the monitor waits
            print(f"rths monitor: no heartbeat from a target on {a.lcm_url} yet; serving anyway",
                  file=sys.stderr)
        if signer is None:
            print("rths monitor: no key (--key, $RTHS_KEY, ~/.config/rths/link.key): the operator's "
                  "HOLD/ABORT are sent unauthenticated (a keyed target refuses them, 804)", file=sys.stderr)
        m = Monitor(t, viewer_token=viewer, operator_token=operator, display_hz=a.display_hz,
                    push_hz=a.push_hz, test=test)

        def ready(port):
            host = a.host if a.host not in ("0.0.0.0", "") else "127.0.0.1"
            print(f"viewer:   http://{host}:{port}/?token={viewer}", flush=True)
            print(f"operator: http://{host}:{port}/?token={operator}", flush=True)
            print(f"rths monitor: serving on {a.host}:{port}; telemetry shown at "
                  f"{a.display_hz:g} Hz (server-side decimation), pushed at {a.push_hz:g} Hz",
                  file=sys.stderr, flush=True)
        try:
            asyncio.run(serve(m, a.host, a.port, ready))
        except KeyboardInterrupt:
            pass
        except OSError as e:
            print(f"rths monitor: cannot serve on {a.host}:{a.port}: {e.strerror or e}", file=sys.stderr)
            return 2
    finally:
        t.close()
    return 0


def _cmd_spy(a):
    from .spy import run_spy
    return run_spy(a.lcm_url, check=a.check)


def _cmd_replay(a):
    from .replay import ReplayError, replay
    try:
        r = replay(a.log, a.lcm_url, speed=a.speed, with_commands=a.with_commands,
                   channels=a.channel, quiet=a.quiet)
    except ReplayError as e:
        print(f"rths replay: {e}", file=sys.stderr)
        return 2
    print(f"replayed {r['published']} messages of {r['events']} ({r['dropped']} dropped: "
          f"{', '.join(f'{k} {v}' for k, v in sorted(r['dropped_by_channel'].items())) or 'none'}) "
          f"in {r['seconds']:.2f} s")
    return 0


def register(sub):
    m = sub.add_parser("monitor", help="the control room: live web page of the target (viewers, one operator)",
                       epilog=EPILOG,
                       description="Serve a web page with live plots of the target's telemetry (desired vs "
                                   "measured displacement and force, tracking error with running NPE/RMS, "
                                   "synchronization subspace, hysteresis, ATS estimates, story drifts, run "
                                   "state, overruns, stale reads, samples lost).  Prints a viewer URL "
                                   "(read-only, any number of sessions) and an operator URL (one session at "
                                   "a time holds the interlock and sees HOLD / ABORT, sent with --key).")
    m.add_argument("--lcm-url", default=DEFAULT_URL, help=f"LCM provider (default {DEFAULT_URL})")
    m.add_argument("--key", metavar="FILE",
                   help="the operator's key file: HOLD/ABORT and keep-alives are signed with it; default: "
                        "$RTHS_KEY, then ~/.config/rths/link.key if it exists (docs/security.md)")
    m.add_argument("--host", default="127.0.0.1",
                   help="address to serve on (default 127.0.0.1; the lab network's address for remote viewers)")
    m.add_argument("--port", type=int, default=8765, help="TCP port (default 8765; 0 = any free port)")
    m.add_argument("--test", help="the test description (TOML): name, monitored DOFs and actuator "
                                  "locations for the labels")
    m.add_argument("--display-hz", type=float, default=128.0,
                   help="telemetry rate shown on the page (default 128 Hz: every 32nd sample at 4096 Hz)")
    m.add_argument("--push-hz", type=float, default=10.0, help="page updates per second (default 10)")
    m.add_argument("--viewer-token", help="viewer token (default: random, printed)")
    m.add_argument("--operator-token", help="operator token (default: random, printed)")
    m.add_argument("--timeout", type=float, default=3.0, help="seconds to wait for a first heartbeat")
    m.set_defaults(func=_cmd_monitor)

    s = sub.add_parser("spy", help="lcm-spy with the RTHS message types (named channels)", epilog=EPILOG,
                       description="Start lcm-spy (from the lcm wheel) with the generated Java types of "
                                   "firmware/msg/*.lcm on its classpath (build/gen/java/rths_lcm.jar).")
    s.add_argument("--lcm-url", default=DEFAULT_URL)
    s.add_argument("--check", action="store_true",
                   help="do not start the GUI: check that the Java types and lcm.jar are there, print the classpath")
    s.set_defaults(func=_cmd_spy)

    r = sub.add_parser("replay", help="replay an lcm-logger log (never re-arms a target)", epilog=EPILOG,
                       description="Publish the messages of an LCM log file with their original timing.  "
                                   "The request channels (RTHS_COMMAND, RTHS_CONFIG, RTHS_GAINS) are dropped "
                                   "unless --with-commands: a replay never uploads, loads, arms or starts a "
                                   "target that listens.")
    r.add_argument("log")
    r.add_argument("--lcm-url", default=DEFAULT_URL)
    r.add_argument("--speed", type=float, default=1.0, help="time scale (2 = twice as fast; 0 = as fast as possible)")
    r.add_argument("--with-commands", action="store_true",
                   help="also replay the command, configuration and gains channels (re-commands a listening target)")
    r.add_argument("--channel", action="append", help="replay only this channel (repeatable)")
    r.add_argument("--quiet", action="store_true")
    r.set_defaults(func=_cmd_replay)
