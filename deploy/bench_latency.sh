#!/usr/bin/env bash
# deploy/bench_latency.sh [SECONDS] -- wake-up latency at 4096 Hz on this machine, as a
# markdown section for docs/benchmarks.md (tests/scripts/bench.sh calls it):
# rths-target --check's own loop and Debian's cyclictest (rt-tests), same rate, CPU,
# priority and duration, one after the other. Run as root (SCHED_FIFO, mlock).
set -uo pipefail
cd "$(dirname "$0")/.."
secs=${1:-30}
bin=build/bin/rths-target
cpu=$(( $(nproc) - 1 ))
load=$(cut -d' ' -f1-3 /proc/loadavg)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "## Wake-up latency at 4096 Hz (rths-target --check, cyclictest)"
echo
echo "\`deploy/bench_latency.sh $secs\`: $secs s each, SCHED_FIFO 80, pinned to CPU $cpu, memory"
echo "locked, period 244 us. Kernel \`$(uname -r)\` ($(uname -v | grep -o 'PREEMPT[_A-Z]*' | head -1)):"
if grep -q ' hypervisor' /proc/cpuinfo; then
  echo "a virtual machine without a PREEMPT_RT kernel, shared with other jobs: this is the"
  echo "measurement, not a target PC's figure (a PREEMPT_RT PC with an isolated CPU: tens of us)."
fi
echo
echo "| tool | wake-ups | p50 us | p99 us | p99.9 us | max us | periods missed |"
echo "|---|---|---|---|---|---|---|"
if [ -x "$bin" ]; then
  "$bin" --check --config /dev/null --rate 4096 --cpu "$cpu" --rt-priority 80 --check-seconds "$secs" \
    > "$tmp/check.txt" 2>&1
  python3 - "$tmp/check.txt" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
m = re.search(r"(\d+) wake-ups, (\d+) periods missed", t)
p = re.search(r"p50 ([\d.]+)  p99 ([\d.]+)  p99\.9 ([\d.]+)  max ([\d.]+)", t)
if m and p:
    print(f"| rths-target --check | {m.group(1)} | " + " | ".join(p.groups()) + f" | {m.group(2)} |")
else:
    print("| rths-target --check | (failed) | | | | | |")
PY
else
  echo "| rths-target --check | (not built) | | | | | |"
fi
if command -v cyclictest >/dev/null; then
  cyclictest -m -q -p 80 -a "$cpu" -t 1 -i 244 -D "$secs" -h 10000 --histfile="$tmp/cyc.txt" \
    > "$tmp/cyc.out" 2>&1
  python3 - "$tmp/cyc.txt" <<'PY'
import re, sys
hist, mx, over = {}, None, 0
for ln in open(sys.argv[1]):
    m = re.match(r"^(\d+)\s+(\d+)", ln)
    if m:
        hist[int(m.group(1))] = int(m.group(2))
    elif ln.startswith("# Max Latencies:"):
        mx = int(ln.split()[-1])
    elif ln.startswith("# Histogram Overflows:"):
        over = int(ln.split()[-1])
n = sum(hist.values()) + over
def pct(q):
    need, acc = q * n, 0
    for us in sorted(hist):
        acc += hist[us]
        if acc >= need:
            return us
    return mx
if n:
    print(f"| cyclictest (rt-tests) | {n} | {pct(.5)} | {pct(.99)} | {pct(.999)} | {mx} | (overflows >10 ms: {over}) |")
else:
    print("| cyclictest (rt-tests) | (failed) | | | | | |")
PY
else
  echo "| cyclictest (rt-tests) | (not installed: make setup) | | | | | |"
fi
echo
echo "cyclictest reports whole microseconds, rths-target --check 0.1 us bins (upper edge). Both"
echo "skip the periods a late wake-up has passed (no burst of catch-up wake-ups), so both count"
echo "fewer than seconds x 4096 wake-ups; rths-target --check also counts the periods missed."
echo "Load average at the start: $load on $(nproc) CPUs."
