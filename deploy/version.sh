#!/usr/bin/env bash
# deploy/version.sh [--deb | --pep440 | --describe]: the project's version from git.
#   A tag vX.Y.Z on HEAD            -> X.Y.Z                      (both)
#   N commits after tag vX.Y.Z      -> deb X.Y.Z+gitN.HASH, pep440 X.Y.Z.postN+gHASH
#   no tag: base = host/pyproject.toml's version, N = commits in HEAD (a pre-release)
#                                   -> deb X.Y.Z~gitN.HASH, pep440 X.Y.Z.devN+gHASH
#   uncommitted changes             -> deb ...+dirty / ~...+dirty, pep440 local ....dirty
#   no git at all                   -> X.Y.Z~unknown / X.Y.Z.dev0
# --describe prints `git describe --tags --always --dirty` (or "unknown").
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:---deb}
base=$(sed -n 's/^version *= *"\([^"]*\)".*/\1/p' host/pyproject.toml | head -1)
if ! git rev-parse --git-dir >/dev/null 2>&1; then
  case $mode in --pep440) echo "$base.dev0";; --describe) echo unknown;; *) echo "$base~unknown";; esac
  exit 0
fi
hash=$(git rev-parse --short=7 HEAD)
dirty=""
git diff --quiet HEAD -- 2>/dev/null || dirty=1
if tag=$(git describe --tags --abbrev=0 --match 'v[0-9]*' 2>/dev/null); then
  up=${tag#v}
  n=$(git rev-list --count "$tag"..HEAD)
  if [ "$n" = 0 ]; then deb=$up; pep=$up; else deb="$up+git$n.$hash"; pep="$up.post$n+g$hash"; fi
else
  n=$(git rev-list --count HEAD)
  deb="$base~git$n.$hash"; pep="$base.dev$n+g$hash"
fi
if [ -n "$dirty" ]; then
  deb="$deb+dirty"
  case $pep in *+*) pep="$pep.dirty";; *) pep="$pep+dirty";; esac
fi
case $mode in
  --deb) echo "$deb";;
  --pep440) echo "$pep";;
  --describe) git describe --tags --always --dirty;;
  *) echo "usage: $0 [--deb | --pep440 | --describe]" >&2; exit 2;;
esac
