#!/bin/bash
# demo.sh -- `make demo`: a full RTHS in real time on the emulated laboratory.
#   seed 001 damped wall (hil/scenarios/seed001_damped.toml), El Centro scaled to the
#   DBE PGA 0.3548 g, 20 s at 1024 Hz: rths-emu (the lab, its own real-time process) and
#   rths-target (the firmware, --io shm:...) exchange over shared memory; `rths run`
#   uploads, arms, starts, gathers the telemetry over LCM and reports.
# Everything LCM runs inside a private network namespace holding only lo (checked by
# tests/link/netns.sh), udpm with ttl=0: nothing leaves this machine.
# Output: runs/demo/ (run file demo.h5 + demo.mat, PNG plots, emulator and target logs,
# the report, and screenshots of the control room: `rths monitor` serves the live page
# during the run, headless Chromium takes monitor-viewer.png / monitor-operator.png).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
SCENARIO=${RTHS_DEMO_TEST:-hil/scenarios/seed001_damped.toml}
# the scenario as the tests run it, but 20 s; this shared VM misses a few periods per
# second (docs/target-pc.md): tolerate them here (a lab PC with an isolated CPU keeps 0)
SETS=(--set 'test.duration="20 s"' --set 'test.name="demo: seed 001 damped wall, El Centro DBE"'
      --set safety.overrun_budget=2000)
OUT=${RTHS_DEMO_OUT:-runs/demo}
URL="udpm://239.255.76.67:7667?ttl=0"

if [ "${RTHS_DEMO_INNER:-0}" != 1 ]; then
  make --no-print-directory -j2 build
  userns=()
  [ "$(id -u)" = 0 ] || userns=(--map-root-user)
  echo "demo: entering a private network namespace (unshare --net ${userns[*]})"
  exec unshare --net "${userns[@]}" env RTHS_DEMO_INNER=1 \
    bash tests/link/netns.sh run bash "$0" "$@"
fi

# ---- inside the namespace (netns.sh refused anything but lo) ----
links=$(ip -br link | awk '{print $1}' | tr '\n' ' ')
[ "$links" = "lo " ] || { echo "demo: namespace not private ($links)" >&2; exit 3; }
PY=".venv/bin/python"
export PYTHONPATH="$ROOT/host${PYTHONPATH:+:$PYTHONPATH}"
RTHS=("$PY" -m rths.cli)
mkdir -p "$OUT"
# keyed, as a production target (docs/security.md): a demo key in a private folder, the
# target started with --key, the CLI finds it through RTHS_KEY
KEYDIR=$(mktemp -d)
"${RTHS[@]}" key new "$KEYDIR/link.key" >/dev/null
export RTHS_KEY="$KEYDIR/link.key"
NAME="rths-demo-$$"
"${RTHS[@]}" compile "$SCENARIO" "$OUT/demo.blob" "${SETS[@]}" --overwrite
RATE=$("$PY" -c "import sys; from rths import testdesc; print(testdesc.load(sys.argv[1]).rate_hz)" "$SCENARIO")

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -f "/dev/shm/$NAME"
  rm -rf "$KEYDIR"
}
trap cleanup EXIT
ncpu=$(nproc)
tcpu=(); ecpu=()
if [ "$ncpu" -ge 2 ]; then tcpu=(--cpu 0); ecpu=(--cpu 1); fi
build/bin/rths-target --key "$RTHS_KEY" --rate "$RATE" --lcm-url "$URL" --io "shm:$NAME" "${tcpu[@]}" \
  >"$OUT/target.log" 2>&1 &
pids+=($!)
build/bin/rths-emu --shm "$NAME" --config "$OUT/demo.blob" --rate "$RATE" "${ecpu[@]}" \
  --stats "$OUT/emu_stats.json" >"$OUT/emu.log" 2>&1 &
EMU=$!
pids+=($EMU)
# the control room: the live page during the run (screenshots by headless Chromium)
"${RTHS[@]}" monitor --lcm-url "$URL" --port 0 --test "$SCENARIO" >"$OUT/monitor.urls" 2>"$OUT/monitor.log" &
pids+=($!)
for _ in $(seq 100); do [ "$(grep -c '^\(viewer\|operator\):' "$OUT/monitor.urls" 2>/dev/null)" = 2 ] && break; sleep 0.1; done
VIEWER=$(sed -n 's/^viewer: *//p' "$OUT/monitor.urls"); OPERATOR=$(sed -n 's/^operator: *//p' "$OUT/monitor.urls")
SHOTS=
if [ -n "$VIEWER" ]; then
  echo "demo: control room at $VIEWER (viewer) and $OPERATOR (operator)"
  "$PY" tests/demo/monitor_shots.py "$OUT" "$VIEWER" "$OPERATOR" "$URL" &
  SHOTS=$!
fi
sleep 0.5
rc=0
"${RTHS[@]}" run "$SCENARIO" "${SETS[@]}" --lcm-url "$URL" -o "$OUT/demo.h5" --overwrite --mat --plots "$OUT" || rc=$?
[ -n "$SHOTS" ] && { wait "$SHOTS" || echo "demo: monitor screenshots failed" >&2; }
kill -TERM "$EMU" 2>/dev/null || true
wait "$EMU" 2>/dev/null || true
cat "$OUT/emu.log"
"${RTHS[@]}" report "$OUT/demo.h5" --out "$OUT" >/dev/null && echo "wrote $OUT/report.png, $OUT/report.html"
echo "demo: done (exit $rc); outputs in $OUT/"
exit $rc
