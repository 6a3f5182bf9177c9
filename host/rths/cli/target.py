"""Single steps against a running target: upload, load, arm, start, stop, hold, abort,
reset, disarm, status, record."""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from .common import (EPILOG, EXIT_FAIL, EXIT_OK, DeferInterrupts, SpoolPump, check_output, link_opts,
                     key_hint, load_test, overwrite_opt, report_disk_full, set_opt, target)


def _cmd_upload(a):
    if a.file.endswith(".toml"):
        _, blob, _ = load_test(a.file, a.set)
    else:
        blob = Path(a.file).read_bytes()
    t = target(a)
    try:
        up = t.upload(blob)
        print(f"uploaded {len(blob)} bytes: {up.chunks} chunk(s), resent {up.resent}, "
              f"{up.seconds:.2f} s, config id {up.config_id:08x} (staged)")
        if a.load:
            ack = t.load()
            print(f"LOAD: state {ack.state_name}")
    finally:
        t.close()
    return EXIT_OK


def _cmd_simple(a):
    t = target(a)
    try:
        if a.cmd == "start" and a.arm:
            ack = t.arm_and_start()
        elif a.cmd == "start" and not a.no_wait:
            deadline = time.monotonic() + 30
            while True:  # START is refused (701) while the arm ramp runs: retried
                ack = t.request("start", check=False)
                if ack.ok or ack.state_name != "ARMED" or time.monotonic() > deadline:
                    break
                time.sleep(0.02)
        else:
            ack = t.request(a.cmd, check=False)
        print(f"{ack.cmd_name}: code {ack.code} ({ack.message}), state {ack.state_name}")
        if not ack.ok:
            print(f"rths: {ack.cmd_name} refused: code {ack.code} ({ack.message})" + key_hint(ack.code),
                  file=sys.stderr)
        return EXIT_OK if ack.ok else EXIT_FAIL
    finally:
        t.close()


def _cmd_status(a):
    t = target(a)
    try:
        st = t.status()
    finally:
        t.close()
    d = st.as_dict()
    if a.json:
        print(json.dumps(d))
    else:
        print("auth: " + (f"keyed (key id {st.auth_key_id}), boot id {st.boot_id:016x}" if st.auth_enabled
                          else "UNAUTHENTICATED (the target has no --key: anyone on its network can "
                               "command it)"))
        for k, v in d.items():
            print(f"{k}: {v}")
    return EXIT_OK


def _cmd_record(a):
    from ..runsummary import RUNNING
    check_output(a.output, a)
    t = target(a)
    defer = DeferInterrupts("rths record")
    interrupted = False
    try:
        t.start_recording()
        st0 = t.status()
        pump = SpoolPump(t, a.output, attrs={"kind": "record", "rate_hz": st0.rate_hz})
        try:
            if a.seconds:
                time.sleep(a.seconds)
                st = t.status()
            else:
                st = t.wait_state(*a.until.split(","), timeout=a.max_seconds)
                time.sleep(0.3)
        except KeyboardInterrupt:             # Ctrl-C ends the recording; the file is written
            defer.__enter__()
            interrupted = True
            print("\nrths record: interrupted: writing what was recorded", file=sys.stderr)
            st = t.last_status or st0
        finally:
            spool = pump.stop()
            rec = t.stop_recording()
    finally:
        t.close()
    if not interrupted:
        defer.__enter__()
    try:
        return _record_finish(a, rec, st, spool, RUNNING)
    finally:
        defer.__exit__(None, None, None)


def _record_finish(a, rec, st, spool, RUNNING):
    import numpy as np
    from .. import runfile
    data = {name: rec.column(name) for name in rec.channels}
    data["seq"] = rec.seq
    s = {"samples_total": len(rec), "samples_lost": rec.lost, "gaps": [list(g) for g in rec.gaps],
         "duplicates": rec.duplicates, "final_state": st.state_name,
         "samples_received": int((np.asarray(data["state"]) == RUNNING).sum()) if len(rec) else 0}
    print(f"recorded {len(rec)} samples, lost {rec.lost}, state {st.state_name}")
    try:
        runfile.finish(spool, data, summary=s, mat=a.mat,
                       attrs={"kind": "record", "rate_hz": st.rate_hz, "lcm_url": a.lcm_url})
    except runfile.DiskFull as e:
        return report_disk_full(e)
    print(f"wrote {a.output}")
    return EXIT_OK if rec.lost == 0 else EXIT_FAIL


def register(sub):
    u = sub.add_parser("upload", help="upload a test (TOML) or blob to the target (staged)", epilog=EPILOG)
    u.add_argument("file", help="TEST.toml or a blob file")
    set_opt(u)
    u.add_argument("--load", action="store_true", help="LOAD it after the upload")
    link_opts(u)
    u.set_defaults(func=_cmd_upload)

    for name, hlp in (("load", "activate the staged configuration"),
                      ("arm", "ARM: ramp to the initial command"),
                      ("start", "START the run (retried while the arm ramp runs)"),
                      ("stop", "STOP a running test (-> DONE)"),
                      ("hold", "HOLD: ramp to the measured position and stay"),
                      ("abort", "ABORT"), ("reset", "RESET (-> CONFIGURED)"),
                      ("disarm", "DISARM (ARMED -> CONFIGURED)")):
        p = sub.add_parser(name, help=hlp, description=hlp + ".", epilog=EPILOG)
        link_opts(p)
        if name == "start":
            p.add_argument("--arm", action="store_true", help="ARM first")
            p.add_argument("--no-wait", action="store_true", help="one START, no retry")
        p.set_defaults(func=_cmd_simple, cmd=name)

    st = sub.add_parser("status", help="the target's latest heartbeat", epilog=EPILOG)
    link_opts(st)
    st.add_argument("--json", action="store_true")
    st.set_defaults(func=_cmd_status)

    rc = sub.add_parser("record", help="record telemetry into a run file", epilog=EPILOG,
                        description="Record the target's telemetry for --seconds, or until a state in "
                                    "--until, into a run file (no configuration in it).")
    rc.add_argument("-o", "--output", required=True)
    rc.add_argument("--seconds", type=float, help="record this long")
    rc.add_argument("--until", default="DONE,HOLD,ABORTED", help="states that end the recording")
    rc.add_argument("--max-seconds", type=float, default=600.0)
    rc.add_argument("--mat", action="store_true")
    overwrite_opt(rc)
    link_opts(rc)
    rc.set_defaults(func=_cmd_record)
