#!/usr/bin/env bash
# deploy/rootfs.sh -- Debian bookworm root trees for the clean-Debian test and the
# target image (tests/deploy/, deploy/image.sh). Debian's own tools only: mmdebstrap
# builds, apt installs, chroot runs; the mirror is this machine's (debian_sources.py).
#
#   rootfs.sh base NAME VARIANT PKG,PKG,...   -> prints the path of a root tarball, cached
#       under $RTHS_DEPLOY_CACHE (default build/deploy-cache) and keyed by the variant,
#       the package list, the apt sources and the mmdebstrap version; built when missing.
#       apt's package lists are kept in it (apt-get update then only revalidates).
#   rootfs.sh unpack TARBALL DIR              -> DIR holds the root (DIR emptied first)
#   rootfs.sh run DIR COMMAND...              -> COMMAND (sh -c) inside the chroot, in a
#       private mount namespace with /proc, /sys, /dev and this machine's resolv.conf;
#       $RTHS_DEPLOY_CACHE/apt-archives and /pip are bind-mounted as apt's and pip's
#       download caches (repeated runs download nothing twice). The mounts vanish with
#       the namespace. pip inside uses this machine's pip settings for reaching PyPI
#       ($PIP_INDEX_URL, $PIP_DEFAULT_TIMEOUT, and the CA bundle of $PIP_CERT or
#       /etc/pip.conf's cert, copied to /etc/ssl/host-ca.crt): the client as set up here.
# Exit 75 (EX_TEMPFAIL) when the Debian registry cannot be reached; callers skip then.
set -euo pipefail
cd "$(dirname "$0")/.."
cache=${RTHS_DEPLOY_CACHE:-build/deploy-cache}
suite=bookworm
net_re='Could not resolve|Temporary failure resolving|Failed to fetch|Connection (timed out|refused|failed)|Network is unreachable|Unable to connect|No route to host|Cannot initiate the connection'

cmd=${1:-}
shift || true
case $cmd in
base)
  name=$1 variant=$2 pkgs=$3
  mkdir -p "$cache"
  sources=$(python3 deploy/debian_sources.py "$suite")
  key=$( { echo "$variant"; echo "$pkgs" | tr ',' '\n' | LC_ALL=C sort; echo "$sources"; mmdebstrap --version; } |
         sha256sum | cut -c1-16)
  tar=$cache/root-$name-$key.tar
  if [ -s "$tar" ]; then echo "$tar"; exit 0; fi
  printf '%s\n' "$sources" > "$cache/sources-$key.list"
  log=$cache/root-$name-$key.log
  t0=$(date +%s)
  part=$cache/.part-root-$name-$key.tar  # mmdebstrap picks the format from the extension
  if ! mmdebstrap --variant="$variant" --include="$pkgs" --skip=cleanup/apt/lists \
        --aptopt='Acquire::Retries "3"' "$suite" "$part" "$cache/sources-$key.list" >"$log" 2>&1; then
    rm -f "$part"
    if grep -qE "$net_re" "$log"; then
      echo "rootfs: the Debian registry cannot be reached ($log)" >&2; exit 75
    fi
    tail -20 "$log" >&2; echo "rootfs: mmdebstrap failed ($log)" >&2; exit 1
  fi
  mv "$part" "$tar"
  echo "rootfs: built $tar ($(du -m "$tar" | cut -f1) MiB) in $(( $(date +%s) - t0 )) s" >&2
  echo "$tar"
  ;;
unpack)
  tar=$1 dir=$2
  rm -rf "$dir"
  mkdir -p "$dir"
  tar -C "$dir" --numeric-owner -xpf "$tar"
  ;;
run)
  dir=$(cd "$1" && pwd)
  shift
  mkdir -p "$cache/apt-archives/partial" "$cache/pip"
  ac=$(cd "$cache" && pwd)
  cp -L /etc/resolv.conf "$dir/etc/resolv.conf" 2>/dev/null || true
  mkdir -p "$dir/root/.cache/pip"
  penv=()
  ca=${PIP_CERT:-$(sed -n 's/^ *cert *= *//p' /etc/pip.conf 2>/dev/null | head -1)}
  if [ -n "$ca" ] && [ -f "$ca" ]; then
    cp -L "$ca" "$dir/etc/ssl/host-ca.crt"
    penv+=(PIP_CERT=/etc/ssl/host-ca.crt)
  fi
  for v in PIP_INDEX_URL PIP_EXTRA_INDEX_URL PIP_DEFAULT_TIMEOUT PIP_TRUSTED_HOST; do
    [ -n "${!v:-}" ] && penv+=("$v=${!v}")
  done
  # shellcheck disable=SC2016
  unshare --mount --fork -- /bin/sh -c '
    set -e
    d=$1; ac=$2; penv=$3; shift 3
    mount -t proc proc "$d/proc"
    mount --rbind /sys "$d/sys"
    mount --rbind /dev "$d/dev"
    mount --bind "$ac/apt-archives" "$d/var/cache/apt/archives"
    mount --bind "$ac/pip" "$d/root/.cache/pip"
    exec chroot "$d" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LANG=C.UTF-8 \
      DEBIAN_FRONTEND=noninteractive PIP_DISABLE_PIP_VERSION_CHECK=1 $penv /bin/sh -c "$*"' \
      rootfs "$dir" "$ac" "${penv[*]:-}" "$@"
  ;;
*)
  echo "usage: rootfs.sh base NAME VARIANT PKGS | unpack TARBALL DIR | run DIR COMMAND..." >&2
  exit 2
  ;;
esac
