#!/usr/bin/env bash
# deploy/build-deb.sh OBJ OUT VERSION -- the Debian package rths-target (make deb).
# OBJ: the package build tree (OBJ/bin/rths-target, built with Debian's hardening
# flags by deploy/deploy.mk); OUT: where the .deb, the lintian report and the staging
# tree go. debian/ holds the packaging; it is copied into a staging tree with the
# binary, its man page (help2man from --help/--version), the unit, the configuration,
# the key script and a changelog made from git, then built with dpkg-buildpackage
# (debhelper) and checked with lintian.
set -euo pipefail
cd "$(dirname "$0")/.."
obj=$1 out=$2 ver=$3
for t in dpkg-buildpackage dh help2man lintian; do
  command -v $t >/dev/null || { echo "deb: $t missing (make setup)" >&2; exit 1; }
done
stage=$out/stage/rths-target-$ver
rm -rf "$out"
mkdir -p "$stage"
cp -r debian "$stage/"
install -m 0755 "$obj/bin/rths-target" "$stage/rths-target"
install -m 0755 deploy/rths-target-keygen "$stage/rths-target-keygen"
install -m 0644 deploy/rths-target.conf "$stage/rths-target.conf"
install -m 0644 firmware/target/rths-target.service "$stage/debian/rths-target.service"
install -m 0644 docs/target-pc.md "$stage/target-pc.md"
rm -f "$stage/debian/rths-target.h2m"
help2man --no-info --section=1 --include=debian/rths-target.h2m \
  --name="RTHS controller firmware for a Linux real-time PC" \
  --version-string="$ver" -o "$stage/rths-target.1" "$stage/rths-target"
# static libraries inside the binary (Debian policy 7.8: Built-Using)
bu=""
for p in glib2.0:libglib2.0-dev pcre2:libpcre2-dev; do
  v=$(dpkg-query -W -f='${Version}' "${p#*:}")
  bu="${bu:+$bu, }${p%%:*} (= $v)"
done
echo "$bu" > "$stage/built-using"
when=$(git log -1 --format=%cD 2>/dev/null || date -R)
desc=$(deploy/version.sh --describe)
cat > "$stage/debian/changelog" <<EOC
rths-target ($ver) unstable; urgency=medium

  * Built from git $desc by make deb.

 -- RTHS controller maintainers <rths-maintainers@example.org>  $when
EOC
( cd "$stage" && dpkg-buildpackage -b -uc -us --no-check-builddeps >../../build.log 2>&1 ) || {
  tail -30 "$out/build.log" >&2; echo "deb: dpkg-buildpackage failed ($out/build.log)" >&2; exit 1; }
deb=$(ls "$out"/stage/rths-target_*.deb)
mv "$deb" "$out/"
deb=$out/$(basename "$deb")
# lintian (pedantic, info): clean; a tag overridden is explained in debian/rths-target.lintian-overrides
lintian --pedantic --info --display-info --show-overrides "$deb" > "$out/lintian.txt" 2>&1 || true
echo "deb: $deb ($(du -k "$deb" | cut -f1) KiB)"
if grep -qE '^[EW]: ' "$out/lintian.txt"; then
  echo "deb: lintian (E/W tags, see $out/lintian.txt):" >&2
  grep -E '^[EW]: ' "$out/lintian.txt" >&2
fi
grep -E '^[EWIPO]: ' "$out/lintian.txt" | sed 's/^/  lintian /' || echo "  lintian: clean"
