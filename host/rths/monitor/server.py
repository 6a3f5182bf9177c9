"""`rths monitor`: the control room's web page (aiohttp + WebSocket).

One process subscribes to the target's telemetry, status, fault and channel-table
channels (rths.link.Target) and serves

    GET /?token=T       the page (static/index.html: uPlot, served from the package)
    GET /static/...     its assets (package data of the wheel: no CDN)
    GET /ws?token=T     the live feed (JSON messages, 10 Hz) and, for the operator, commands
    GET /api/state?token=T   the same figures as JSON (scripts, tests)

Roles (docs/user-guide.md "The control room"):
  * viewer   (the viewer token): any number; read-only.  A command from a viewer is
    refused by the server and never reaches the target.
  * operator (the operator token): exactly one session holds the interlock; it sees
    HOLD / ABORT, which the server sends to the target signed with the key the monitor
    was started with (`--key`, the operator's key; rths.link.Target(key=...)).  A second
    operator session is refused while the first holds (it stays connected as a viewer).
    The operator's page sends a heartbeat every 0.25 s; while it is fresh and the target
    is ARMED or RUNNING the monitor pings the target (signed) so the target's host-lost
    watch (--host-timeout, --host-policy) sees the operator alive.  When the operator's
    connection is lost the pings stop: the target's existing host-lost policy reports it
    (fault event, HOLD with --host-policy hold) once no other host is talking to it.
    A viewer's connection loss changes nothing.
"""
from __future__ import annotations

import asyncio
import json
import math
import secrets
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .feed import DEFAULT_DISPLAY_HZ, Feed

STATIC = Path(__file__).resolve().parent / "static"
PUSH_HZ = 10.0
OPERATOR_ALIVE_S = 1.0      # operator heartbeat older than this: the operator is lost
PING_PERIOD_S = 0.25        # keep-alive to the target on the operator's behalf
COMMANDS = ("hold", "abort")


@dataclass
class Session:
    ws: object
    role: str                  # "viewer" | "operator"
    peer: str
    since: float = field(default_factory=time.time)
    alive: float = field(default_factory=time.monotonic)
    id: int = 0


def _finite(v):
    return v if isinstance(v, (int, str, bool)) or v is None or (isinstance(v, float) and math.isfinite(v)) else None


class Monitor:
    def __init__(self, target, *, viewer_token: str, operator_token: str,
                 display_hz: float = DEFAULT_DISPLAY_HZ, push_hz: float = PUSH_HZ, test=None,
                 log=None):
        self.t = target
        self.viewer_token = viewer_token
        self.operator_token = operator_token
        self.push_hz = float(push_hz)
        self.feed = Feed(target.table, display_hz=display_hz)
        target.add_telemetry_listener(self.feed.take)
        self.sessions: list[Session] = []
        self.operator: Session | None = None
        self.n_sessions = 0
        self.events: list[dict] = []      # operator / command log shown on the page
        self.test = test or {}
        self.log = log or (lambda m: print(f"rths monitor: {m}", file=sys.stderr, flush=True))
        self._last_state = None
        self._rate = None
        self.pings = 0                    # keep-alive pings sent for the operator

    # ---- roles ----
    def role_of(self, token: str | None) -> str | None:
        if token and secrets.compare_digest(token, self.operator_token):
            return "operator"
        if token and secrets.compare_digest(token, self.viewer_token):
            return "viewer"
        return None

    def _event(self, text: str) -> None:
        e = {"time": time.strftime("%H:%M:%S"), "text": text}
        self.events = (self.events + [e])[-50:]
        self.log(text)

    # ---- HTTP ----
    def app(self):
        from aiohttp import web
        app = web.Application()
        app.router.add_get("/", self.index)
        app.router.add_get("/ws", self.websocket)
        app.router.add_get("/api/state", self.api_state)
        app.router.add_static("/static/", STATIC, show_index=False)
        app.on_startup.append(self._start_tasks)
        app.on_cleanup.append(self._stop_tasks)
        return app

    async def index(self, request):
        from aiohttp import web
        if self.role_of(request.query.get("token")) is None:
            return web.Response(status=403, text="rths monitor: a viewer or operator token is needed "
                                                  "(?token=...; printed when the monitor starts)\n")
        return web.FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def api_state(self, request):
        from aiohttp import web
        if self.role_of(request.query.get("token")) is None:
            return web.json_response({"error": "token"}, status=403)
        return web.json_response(self.snapshot())

    def snapshot(self) -> dict:
        st = self.t.last_status
        return {"status": self.status_dict(st), "figures": self.feed.figures(),
                "last": self.feed.last, "last_shown": self.feed.last_shown,
                "viewers": sum(1 for s in self.sessions if s.role == "viewer"),
                "operator": None if self.operator is None else
                {"id": self.operator.id, "peer": self.operator.peer, "since": self.operator.since},
                "events": self.events}

    @staticmethod
    def status_dict(st) -> dict | None:
        if st is None:
            return None
        keys = ("state", "state_name", "tick", "run_tick", "rate_hz", "overruns", "worst_tick_ns",
                "mean_tick_ns", "worst_wake_ns", "mean_wake_ns", "fault", "fault_tick", "last_error",
                "telem_seq", "telem_dropped", "telem_sent", "ats_amp", "ats_delay", "config_id",
                "stale_reads", "hal_errors", "rt_fifo", "auth_enabled", "schema_version", "io")
        d = {k: _finite(getattr(st, k, None)) for k in keys}
        d["age_s"] = round(time.monotonic() - st.received_at, 3)
        return d

    # ---- WebSocket ----
    async def websocket(self, request):
        from aiohttp import WSMsgType, web
        role = self.role_of(request.query.get("token"))
        if role is None:
            return web.Response(status=403, text="token needed\n")
        ws = web.WebSocketResponse(heartbeat=5.0)
        await ws.prepare(request)
        self.n_sessions += 1
        s = Session(ws, "viewer", request.remote or "?", id=self.n_sessions)
        refused = None
        if role == "operator":
            if self.operator is None:
                s.role = "operator"
                self.operator = s
                self._event(f"operator session {s.id} ({s.peer}) holds the interlock")
            else:
                refused = (f"refused: operator session {self.operator.id} ({self.operator.peer}) "
                           f"holds the interlock since {time.strftime('%H:%M:%S', time.localtime(self.operator.since))}")
                self._event(f"second operator session {s.id} ({s.peer}) {refused}; connected as a viewer")
        self.sessions.append(s)
        await ws.send_str(json.dumps({"type": "hello", "role": s.role, "session": s.id,
                                      "refused": refused, "commands": list(COMMANDS) if s.role == "operator" else [],
                                      "test": self.test, "display_hz": self.feed.display_hz,
                                      "push_hz": self.push_hz}))
        try:
            async for msg in ws:
                if msg.type != WSMsgType.TEXT:
                    continue
                try:
                    m = json.loads(msg.data)
                except ValueError:
                    continue
                await self._on_message(s, m)
        finally:
            self.sessions = [x for x in self.sessions if x is not s]
            if self.operator is s:
                self.operator = None
                self._event(f"operator session {s.id} disconnected: the interlock is free; "
                            "keep-alive to the target stopped")
        return ws

    async def _on_message(self, s: Session, m: dict) -> None:
        kind = m.get("type")
        if kind == "alive":
            s.alive = time.monotonic()
            return
        if kind != "command":
            return
        cmd = str(m.get("cmd", ""))
        if s.role != "operator" or self.operator is not s:
            self._event(f"command {cmd!r} from viewer session {s.id} refused (viewers cannot command)")
            await s.ws.send_str(json.dumps({"type": "ack", "cmd": cmd, "ok": False,
                                            "message": "refused: viewers cannot command"}))
            return
        if cmd not in COMMANDS:
            await s.ws.send_str(json.dumps({"type": "ack", "cmd": cmd, "ok": False,
                                            "message": f"unknown command (the page sends {', '.join(COMMANDS)})"}))
            return
        s.alive = time.monotonic()
        t0 = time.monotonic()
        loop = asyncio.get_running_loop()
        try:
            a = await loop.run_in_executor(None, lambda: self.t.request(cmd, timeout=1.0, check=False))
            res = {"type": "ack", "cmd": cmd, "ok": a.ok, "code": a.code, "state": a.state_name,
                   "message": a.message, "ms": round(1000 * (time.monotonic() - t0), 1)}
        except Exception as e:  # noqa: BLE001 -- a link error is reported on the page
            res = {"type": "ack", "cmd": cmd, "ok": False, "message": f"{type(e).__name__}: {e}"}
        self._event(f"operator session {s.id}: {cmd.upper()} -> "
                    + (f"code {res.get('code')} state {res.get('state')} in {res.get('ms')} ms"
                       if "code" in res else res["message"]))
        await s.ws.send_str(json.dumps(res))

    # ---- background tasks ----
    async def _start_tasks(self, app):
        self._tasks = [asyncio.create_task(self._push_loop()), asyncio.create_task(self._keepalive_loop())]

    async def _stop_tasks(self, app):
        for t in self._tasks:
            t.cancel()
        for s in list(self.sessions):
            await s.ws.close()

    async def _push_loop(self):
        period = 1.0 / self.push_hz
        while True:
            await asyncio.sleep(period)
            try:
                self._push_once_prepare()
                st = self.t.last_status
                data = self.feed.drain()
                msg = {"type": "tick", "status": self.status_dict(st), "figures": self.feed.figures(),
                       "data": data, "events": self.events[-10:],
                       "viewers": sum(1 for s in self.sessions if s.role == "viewer"),
                       "operator": self.operator is not None}
                text = json.dumps(msg, allow_nan=False, default=float) if data is None else \
                    json.dumps(_clean(msg), allow_nan=False)
            except Exception as e:  # noqa: BLE001 -- keep serving
                self.log(f"push failed: {type(e).__name__}: {e}")
                continue
            for s in list(self.sessions):
                try:
                    await asyncio.wait_for(s.ws.send_str(text), timeout=2.0)
                except Exception:  # noqa: BLE001 -- a slow or gone viewer affects nobody else
                    self.sessions = [x for x in self.sessions if x is not s]
                    if self.operator is s:
                        self.operator = None
                        self._event(f"operator session {s.id} lost (send failed)")

    def _push_once_prepare(self):
        st = self.t.last_status
        if st is None:
            return
        if st.rate_hz and st.rate_hz != self._rate:
            self._rate = st.rate_hz
            self.feed.set_rate(st.rate_hz)
        if self._last_state != st.state_name:
            if st.state_name == "ARMED" and self._last_state not in (None, "ARMED"):
                self.feed.reset()            # a new run: new running figures
            self._last_state = st.state_name

    async def _keepalive_loop(self):
        loop = asyncio.get_running_loop()
        while True:
            await asyncio.sleep(PING_PERIOD_S)
            op = self.operator
            st = self.t.last_status
            if op is None or st is None or st.state_name not in ("ARMED", "RUNNING"):
                continue
            if time.monotonic() - op.alive > OPERATOR_ALIVE_S:
                continue                      # the operator's page is silent: no keep-alive
            try:
                a = await loop.run_in_executor(None, lambda: self.t.request("ping", timeout=0.5, check=False))
                self.pings += 1
                import os
                if os.environ.get("RTHS_MONITOR_DEBUG"):
                    self.log(f"ping {a.code} {a.state_name}")
            except Exception as e:  # noqa: BLE001 -- a missed ping is what the watch is for
                self.log(f"keep-alive ping failed: {type(e).__name__}: {e}")


def _clean(o):
    """JSON without NaN/Inf (null instead)."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        if o and isinstance(o[0], float):
            return [v if math.isfinite(v) else None for v in o]
        return [_clean(v) for v in o]
    return o


def describe_test(path) -> dict:
    """What the page shows from the test description: name, monitored DOFs (1-based, as in
    the TOML), actuator locations (for the hysteresis titles)."""
    from .. import testdesc
    from ..labels import actuator_location, drift_series
    d = testdesc.load(path)
    acts = [{"index": k, "location": actuator_location(a["dof_i"], a["dof_j"])}
            for k, a in enumerate(d.actuators)]
    drifts = [{"label": lab, "mon": k, "below": b} for lab, k, b in drift_series(list(d.monitor))]
    return {"name": d.name, "monitor_dofs": [int(x) + 1 for x in d.monitor], "actuators": acts,
            "drifts": drifts, "duration_s": d.duration, "rate_hz": d.rate_hz}


async def serve(monitor: Monitor, host: str, port: int, ready=None):
    from aiohttp import web
    runner = web.AppRunner(monitor.app(), access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, host, port)
    await site.start()
    real = site._server.sockets[0].getsockname()[1]
    if ready:
        ready(real)
    try:
        while True:
            await asyncio.sleep(3600)
    finally:
        await runner.cleanup()
