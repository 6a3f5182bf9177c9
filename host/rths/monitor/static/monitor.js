/* rths monitor page: live plots of the decimated telemetry (uPlot), status, and for the
 * operator session HOLD / ABORT.  Everything the page shows comes from the server's
 * WebSocket (/ws); the server decides the role (viewer / operator) from the token. */
"use strict";
(function () {
  const q = new URLSearchParams(location.search);
  const token = q.get("token") || "";
  const WINDOW_S = +(q.get("window") || 20);          // seconds of history in the plots
  const M = { role: null, session: null, refused: null, lastShown: null, test: {},
              names: [], acks: [], messages: 0, points: 0, status: null, figures: null };
  window.rthsMonitor = M;                               // read by tests and by curious users

  const $ = (id) => document.getElementById(id);
  const buf = { seq: [], x: [], series: {} };           // rolling window of decimated samples
  let s0 = null, rate = 4096, displayHz = 128, ws = null, aliveTimer = null;

  // ---- plots ----
  const W = 440, H = 220;
  function mk(id, series, yLabel) {
    const el = $(id);
    const opts = { width: W, height: H, scales: { x: { time: false } },
                   axes: [{ label: "run time [s]" }, { label: yLabel }],
                   series: [{}].concat(series.map(([label, stroke]) => ({ label, stroke, width: 1.2 }))) };
    return new uPlot(opts, [[]].concat(series.map(() => [])), el);
  }
  const plots = {
    disp: mk("p-disp", [["x_d desired", "#1f5fbf"], ["x_m measured", "#d35400"], ["command", "#8a8f99"]], "mm"),
    force: mk("p-force", [["act 1 measured", "#d35400"], ["MR desired", "#1f5fbf"], ["act 2 measured", "#2e8b57"]], "kN"),
    err: mk("p-err", [["x_d - x_m", "#c0392b"]], "mm"),
    ats: mk("p-ats", [["amplitude", "#1f5fbf"], ["delay [ms]", "#d35400"]], "1 | ms"),
    drift: mk("p-drift", [["1", "#1f5fbf"], ["2", "#d35400"], ["3", "#2e8b57"], ["4", "#8e44ad"], ["5", "#7f8c8d"], ["6", "#c0392b"]], "mm"),
  };

  function xy(id, xs, ys, xl, yl) {
    const c = document.querySelector(`#${id} canvas`), g = c.getContext("2d");
    g.clearRect(0, 0, c.width, c.height);
    const pad = 40, w = c.width - pad - 10, h = c.height - pad - 10;
    const fin = (v) => v !== null && isFinite(v);
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (let i = 0; i < xs.length; i++) if (fin(xs[i]) && fin(ys[i])) {
      x0 = Math.min(x0, xs[i]); x1 = Math.max(x1, xs[i]); y0 = Math.min(y0, ys[i]); y1 = Math.max(y1, ys[i]);
    }
    g.strokeStyle = "#999"; g.strokeRect(pad, 10, w, h);
    g.fillStyle = "#333"; g.font = "11px sans-serif";
    g.fillText(xl, pad + w / 2 - 20, c.height - 5);
    g.save(); g.translate(11, 10 + h / 2 + 20); g.rotate(-Math.PI / 2); g.fillText(yl, 0, 0); g.restore();
    if (!(x1 > x0) || !(y1 >= y0)) return;
    if (y1 === y0) { y0 -= 1; y1 += 1; }
    g.fillText(x0.toPrecision(3), pad, c.height - 18); g.fillText(x1.toPrecision(3), pad + w - 30, c.height - 18);
    g.fillText(y1.toPrecision(3), 2, 18); g.fillText(y0.toPrecision(3), 2, 10 + h);
    g.strokeStyle = "#1f5fbf"; g.lineWidth = 1; g.beginPath();
    let first = true;
    for (let i = 0; i < xs.length; i++) {
      if (!fin(xs[i]) || !fin(ys[i])) { first = true; continue; }
      const px = pad + (xs[i] - x0) / (x1 - x0) * w, py = 10 + h - (ys[i] - y0) / (y1 - y0) * h;
      if (first) { g.moveTo(px, py); first = false; } else g.lineTo(px, py);
    }
    g.stroke();
  }

  const col = (name) => buf.series[name] || null;
  const scaled = (a, k) => a ? a.map((v) => (v === null ? null : v * k)) : buf.x.map(() => null);

  function redraw() {
    const x = buf.x;
    const xd = col("act0.target"), xm = col("act0.disp"), cmd = col("act0.cmd");
    plots.disp.setData([x, scaled(xd, 1e3), scaled(xm, 1e3), scaled(cmd, 1e3)]);
    plots.force.setData([x, scaled(col("act0.force"), 1e-3), scaled(col("mr.f_desired"), 1e-3), scaled(col("act1.force"), 1e-3)]);
    const e = xd && xm ? xd.map((v, i) => (v === null || xm[i] === null ? null : (v - xm[i]) * 1e3)) : null;
    plots.err.setData([x, e || x.map(() => null)]);
    plots.ats.setData([x, scaled(col("ats.amp"), 1), scaled(col("ats.delay"), 1e3)]);
    $("p-ats").querySelector("h2").textContent = "ATS estimates: amplitude [1], delay [ms]" +
      (M.names.length && !col("ats.amp") ? " — no ATS compensator in this configuration" : "");
    const drifts = (M.test.drifts && M.test.drifts.length) ? M.test.drifts :
      [0, 1, 2, 3, 4, 5].map((k) => ({ mon: k, below: k ? k - 1 : null }));
    const dd = [x];
    for (let k = 0; k < 6; k++) {
      const d = drifts[k], u = d ? col("mon" + d.mon) : null, b = d && d.below !== null ? col("mon" + d.below) : null;
      dd.push(u ? u.map((v, i) => (v === null ? null : (v - (b ? b[i] || 0 : 0)) * 1e3)) : x.map(() => null));
    }
    plots.drift.setData(dd);
    if (xd && xm) xy("p-sync", scaled(xd, 1e3), scaled(xm, 1e3), "x_d desired [mm]", "x_m measured [mm]");
    if (xm) xy("p-hyst", scaled(xm, 1e3), scaled(col("act0.force"), 1e-3), "displacement [mm]", "force [kN]");
  }

  function append(d) {
    if (!d || !d.seq.length) return;
    if (d.names.join() !== M.names.join()) {           // a new channel table: start over
      M.names = d.names; buf.seq = []; buf.x = []; buf.series = {}; s0 = null;
    }
    // x axis: the run time (t = 0 on the first RUNNING sample; before it, seq-based and
    // negative once the run has started: the ARM ramp)
    const t = d.series["t"], st = d.series["state"];
    let moved = false;
    for (let i = 0; i < d.seq.length; i++) {
      if (st && st[i] === 3 && (s0 === null || s0.pre)) { s0 = { v: d.seq[i] - Math.round(t[i] * rate), pre: false }; moved = true; }
      if (s0 === null) s0 = { v: d.seq[i], pre: true };
      buf.seq.push(d.seq[i]); buf.x.push((d.seq[i] - s0.v) / rate);
    }
    if (moved) buf.x = buf.seq.map((q) => (q - s0.v) / rate);
    for (const name of d.names) {
      const a = buf.series[name] || (buf.series[name] = new Array(buf.seq.length - d.seq.length).fill(null));
      const v = d.series[name];
      for (let i = 0; i < d.seq.length; i++) a.push(v ? v[i] : null);
    }
    const keep = Math.round(WINDOW_S * displayHz);
    if (buf.seq.length > keep) {
      const cut = buf.seq.length - keep;
      buf.seq.splice(0, cut); buf.x.splice(0, cut);
      for (const k in buf.series) buf.series[k].splice(0, cut);
    }
    const last = {};
    for (const k in d.series) last[k] = d.series[k][d.seq.length - 1];
    last.seq = d.seq[d.seq.length - 1];
    M.lastShown = last;
    M.points += d.seq.length;
    M.buffer = buf;
    redraw();
  }

  const fmt = (v, k, unit, p) => (v === null || v === undefined) ? "—" : (v * k).toFixed(p) + (unit ? " " + unit : "");
  function status(m) {
    const s = m.status, f = m.figures;
    M.status = s; M.figures = f;
    if (s) {
      rate = s.rate_hz || rate;
      $("state").textContent = s.state_name; $("state").className = "state " + s.state_name;
      $("f-state").textContent = s.state_name + (s.age_s > 1.5 ? ` (no heartbeat for ${s.age_s.toFixed(1)} s)` : "");
      $("f-fault").textContent = s.fault ? `${s.fault} at tick ${s.fault_tick}` : "none";
      $("f-rate").textContent = fmt(s.rate_hz, 1, "Hz", 0);
      $("f-overruns").textContent = s.overruns;
      $("f-stale").textContent = s.stale_reads;
      $("f-dropped").textContent = s.telem_dropped;
      $("f-wake").textContent = fmt(s.worst_wake_ns, 1e-3, "", 0) + " / " + fmt(s.mean_wake_ns, 1e-3, "µs", 1);
      $("f-tick").textContent = fmt(s.worst_tick_ns, 1e-3, "", 1) + " / " + fmt(s.mean_tick_ns, 1e-3, "µs", 1);
      $("f-ats-amp").textContent = fmt(s.ats_amp, 1, "", 4);
      $("f-ats-delay").textContent = fmt(s.ats_delay, 1e3, "ms", 2);
    }
    if (f) {
      $("f-npe").textContent = fmt(f.npe_pct, 1, "%", 2);
      $("f-rms").textContent = fmt(f.rms_pct, 1, "%", 2);
      $("f-lost").textContent = `${f.samples_lost} of ${f.samples}`;
      const nth = f.factor === 1 ? "every" : `every ${f.factor}${[, "st", "nd", "rd"][(f.factor % 100 - 20) % 10] || [, "st", "nd", "rd"][f.factor % 100] || "th"}`;
      $("f-shown").textContent = `${nth} sample: ${f.display_hz.toFixed(1)} Hz of ${f.rate_hz.toFixed(0)} Hz (server-side decimation; NPE/RMS/loss use every sample)`;
      displayHz = f.display_hz || displayHz;
    }
    if (M.lastShown && M.lastShown.t !== undefined) $("f-t").textContent = fmt(M.lastShown.t, 1, "s", 2);
    if (m.events) $("events").innerHTML = m.events.map((e) => `<li>${e.time} ${e.text.replace(/</g, "&lt;")}</li>`).join("");
    $("footer").textContent = `rths monitor · ${m.viewers} viewer(s) · operator ${m.operator ? "connected" : "none"} · session ${M.session} (${M.role})`;
  }

  function banner(text) { const b = $("banner"); b.textContent = text; b.hidden = !text; }

  function connect() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    ws = new WebSocket(`${proto}//${location.host}/ws?token=${encodeURIComponent(token)}`);
    ws.onmessage = (ev) => {
      const m = JSON.parse(ev.data);
      M.messages++;
      if (m.type === "hello") {
        M.role = m.role; M.session = m.session; M.refused = m.refused; M.test = m.test || {};
        displayHz = m.display_hz || displayHz;
        $("role").textContent = m.role === "operator" ? "OPERATOR (holds the interlock)" : "viewer (read-only)";
        $("role").className = "badge " + m.role;
        $("commands").hidden = m.role !== "operator";
        if (m.role !== "operator") $("commands").remove();   // a viewer's page has no command buttons at all
        if (m.refused) banner("Operator " + m.refused + " — you are connected as a viewer.");
        if (M.test.name) $("test-name").textContent = M.test.name;
        const a = (M.test.actuators || [])[0];
        if (a) $("hyst-title").textContent = `Hysteresis of the experimental substructure, actuator 1 at ${a.location} [kN vs mm]`;
        if (M.test.drifts) M.test.drifts.forEach((d, k) => { if (plots.drift.series[k + 1]) plots.drift.setSeries(k + 1, {}); });
        if (m.role === "operator") aliveTimer = setInterval(() => ws.readyState === 1 && ws.send('{"type":"alive"}'), 250);
      } else if (m.type === "tick") {
        append(m.data);
        status(m);
      } else if (m.type === "ack") {
        m.pageMs = M.clickAt === undefined ? null : performance.now() - M.clickAt;  // click -> target's answer
        M.acks.push(m);
        banner(`${m.cmd.toUpperCase()}: ${m.ok ? "accepted" : "refused"} — ${m.message}${m.state ? " (state " + m.state + ")" : ""}`);
      }
    };
    ws.onclose = () => { if (aliveTimer) clearInterval(aliveTimer); banner("connection to the monitor lost: reconnecting…"); setTimeout(connect, 1000); };
  }
  document.querySelectorAll("button.cmd").forEach((b) => b.addEventListener("click", () => {
    M.clickAt = performance.now();
    if (ws && ws.readyState === 1) ws.send(JSON.stringify({ type: "command", cmd: b.dataset.cmd }));
  }));
  connect();
})();
