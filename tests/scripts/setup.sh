#!/usr/bin/env bash
# make setup: install what the project needs on a fresh Debian machine.  Idempotent:
# each step is skipped when already done, so repeated `make test` runs cost ~1 s.
set -euo pipefail
cd "$(dirname "$0")/../.."

APT_PKGS=(build-essential pkg-config libeigen3-dev libsundials-dev libcmocka-dev
          libglib2.0-dev python3-venv valgrind iproute2 util-linux libsodium-dev
          clang libclang-rt-14-dev
          debhelper lintian help2man mmdebstrap rt-tests dosfstools mtools fdisk
          openjdk-17-jdk-headless chromium chromium-driver)
# npm (the monitor page's plotting library); nodesource's nodejs ships its own npm
command -v npm >/dev/null 2>&1 || APT_PKGS+=(nodejs npm)

missing=()
for p in "${APT_PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "setup: missing Debian packages: ${missing[*]} (run 'make setup' as root)" >&2
    exit 1
  fi
  echo "setup: installing ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# Python venv with the host package (editable) and its test dependencies.
stamp=.venv/.rths-setup
want=$(cat host/pyproject.toml | sha256sum | cut -c1-16)
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: preparing .venv"
  [ -x .venv/bin/python ] || python3 -m venv .venv
  .venv/bin/pip install -q --upgrade pip >/dev/null
  .venv/bin/pip install -q -e './host[test]'
  echo "$want" > "$stamp"
fi
# byte-compile the host package once: an environment with PYTHONDONTWRITEBYTECODE (CI
# sandboxes) otherwise recompiles every module at every `rths` start (the generated
# rths/_schema.py alone ~50 ms); up-to-date files are skipped, a changed source is
# recompiled in memory by Python as usual
.venv/bin/python -m compileall -q -j 0 host/rths >/dev/null 2>&1 || true

# The monitor page's JavaScript plotting library (uPlot), from the npm registry at the
# version locked in host/rths/monitor/web/package-lock.json, copied into the host package
# (host/rths/monitor/static/vendor/, package data of the wheel; served locally: no CDN).
web=host/rths/monitor/web
vendor=host/rths/monitor/static/vendor
want=$(cat "$web/package.json" "$web/package-lock.json" | sha256sum | cut -c1-16)
if [ "$(cat "$vendor/.stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: npm ci (monitor assets)"
  rm -rf build/npm && mkdir -p build/npm "$vendor"
  cp "$web/package.json" "$web/package-lock.json" build/npm/
  ( cd build/npm && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error >/dev/null )
  cp build/npm/node_modules/uplot/dist/uPlot.iife.min.js build/npm/node_modules/uplot/dist/uPlot.min.css \
     build/npm/node_modules/uplot/LICENSE "$vendor/"
  echo "$want" > "$vendor/.stamp"
fi
