#!/usr/bin/env python3
"""Print this machine's Debian archive entries for SUITE as one-line apt sources.

    deploy/debian_sources.py bookworm   ->   deb [signed-by=...] URI bookworm main
                                             deb [signed-by=...] URI bookworm-updates main ...

The chroots and images of deploy/ use the same Debian mirror as the machine that
builds them (no mirror is named in the project's files). Entries are taken from
/etc/apt/sources.list and /etc/apt/sources.list.d/*.list|*.sources (deb822) when their
suite is SUITE or SUITE-<something> and they are signed by Debian's archive keyring
(or name no keyring, then apt's own trusted keys apply). Exit 1 when none is found.
"""
from __future__ import annotations

import glob
import re
import sys

KEYRING = "/usr/share/keyrings/debian-archive-keyring.gpg"


def deb822(text):
    for para in re.split(r"\n\s*\n", text):
        f = {}
        key = None
        for ln in para.splitlines():
            if ln.startswith("#") or not ln.strip():
                continue
            if ln[0].isspace() and key:
                f[key] += " " + ln.strip()
                continue
            if ":" in ln:
                key, v = ln.split(":", 1)
                key = key.strip().lower()
                f[key] = v.strip()
        if f.get("enabled", "yes").lower() == "no" or "deb" not in f.get("types", "").split():
            continue
        for uri in f.get("uris", "").split():
            for suite in f.get("suites", "").split():
                yield uri, suite, f.get("components", "main").split(), f.get("signed-by", "")


def one_line(text):
    for ln in text.splitlines():
        m = re.match(r"^\s*deb\s+(\[[^\]]*\]\s+)?(\S+)\s+(\S+)\s+(.*)$", ln)
        if not m:
            continue
        opts = m.group(1) or ""
        sb = re.search(r"signed-by=(\S+?)[\s\]]", opts + " ")
        yield m.group(2), m.group(3), m.group(4).split(), sb.group(1) if sb else ""


def main(suite: str) -> int:
    entries = []
    for path in ["/etc/apt/sources.list"] + sorted(glob.glob("/etc/apt/sources.list.d/*.list")):
        try:
            entries += list(one_line(open(path).read()))
        except OSError:
            pass
    for path in sorted(glob.glob("/etc/apt/sources.list.d/*.sources")):
        entries += list(deb822(open(path).read()))
    out = []
    for uri, s, comps, signed in entries:
        if not (s == suite or s.startswith(suite + "-") or s.startswith(suite + "/")):
            continue
        if signed and signed != KEYRING:
            continue
        line = f"deb [signed-by={KEYRING}] {uri} {s} {' '.join(comps)}"
        if line not in out:
            out.append(line)
    if not out:
        print(f"debian_sources: no Debian archive entry for {suite} in /etc/apt", file=sys.stderr)
        return 1
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "bookworm"))
