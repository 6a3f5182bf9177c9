#!/usr/bin/env bash
# deploy/build-wheel.sh OBJ OUT VERSION -- the host package rths as a wheel (make wheel).
# The wheel holds the Python package (host/rths) and, under rths/_bundle/ with their
# source-tree paths (rths/_paths.py), the run-time files the host reads:
#   build/lib/librthssil.so           the SIL runner (ctypes), SUNDIALS linked in
#                                     statically (deploy/deploy.mk), stripped
#   build/gen/python/rths_lcm/        the lcm-gen Python types of firmware/msg/*.lcm
# (the channel table and the schema are Python modules of the package: rths._schema)
# Version: VERSION (PEP 440, from git: deploy/version.sh --pep440). Tag
# py3-none-linux_x86_64: any Python 3 (ctypes, no extension module), this platform.
set -euo pipefail
cd "$(dirname "$0")/.."
obj=$1 out=$2 ver=$3
py=${PY:-.venv/bin/python}
so=$obj/lib/librthssil.so
[ -f "$so" ] || { echo "wheel: $so missing" >&2; exit 1; }
[ -f build/gen/python/rths_lcm/__init__.py ] || { echo "wheel: build/gen/python missing (make gen)" >&2; exit 1; }
stage=$out/stage
rm -rf "$out"
mkdir -p "$stage"
cp host/pyproject.toml "$stage/"
cp -r host/rths "$stage/rths"
find "$stage" -name __pycache__ -prune -exec rm -rf {} + -o -name '*.egg-info' -prune -exec rm -rf {} +
b=$stage/rths/_bundle
mkdir -p "$b/build/lib" "$b/build/gen/python"
install -m 0755 "$so" "$b/build/lib/librthssil.so"
strip --strip-unneeded "$b/build/lib/librthssil.so"
cp -r build/gen/python/rths_lcm "$b/build/gen/python/"
# the Java types for lcm-spy (rths spy), when the JDK built them
if [ -f build/gen/java/rths_lcm.jar ]; then
  mkdir -p "$b/build/gen/java" && cp build/gen/java/rths_lcm.jar "$b/build/gen/java/"
fi
find "$b" -name __pycache__ -prune -exec rm -rf {} +
( cd "$b" && { echo "# rths wheel bundle $ver (deploy/build-wheel.sh): files the host reads, source-tree paths"; \
  find . -type f ! -name MANIFEST | sed 's|^\./||' | LC_ALL=C sort; } > MANIFEST )
# the version from git, in the package metadata and in rths.__version__
sed -i "s/^version = \".*\"/version = \"$ver\"/" "$stage/pyproject.toml"
sed -i "s/^__version__ = \".*\"/__version__ = \"$ver\"/" "$stage/rths/__init__.py"
grep -q "^__version__ = \"$ver\"" "$stage/rths/__init__.py" || { echo "wheel: cannot set __version__" >&2; exit 1; }
# the bundle joins the package data host/pyproject.toml declares (the monitor's page assets)
bundle_data='rths = ["_bundle/MANIFEST", "_bundle/**/*"]'
if grep -q '^\[tool\.setuptools\.package-data\]' "$stage/pyproject.toml"; then
  sed -i "/^\[tool\.setuptools\.package-data\]/a $bundle_data" "$stage/pyproject.toml"
else
  printf '\n[tool.setuptools.package-data]\n%s\n' "$bundle_data" >> "$stage/pyproject.toml"
fi
"$py" -m pip wheel -q --no-deps -w "$out" "$stage" \
  -C--build-option=--plat-name=linux_x86_64 -C--build-option=--python-tag=py3 >"$out/build.log" 2>&1 || {
  tail -20 "$out/build.log" >&2; echo "wheel: pip wheel failed ($out/build.log)" >&2; exit 1; }
whl=$(ls "$out"/rths-*.whl)
echo "wheel: $whl ($(du -k "$whl" | cut -f1) KiB)"
