"""rths key new|install|show: link authentication keys (rths.keys, docs/security.md)."""
from __future__ import annotations

import sys

from ..keys import KeyFileError, fingerprint, install_key, load_key, new_key


# ---- CLI: `rths key ...` --------------------------------------------------------------
def _cmd_new(a) -> int:
    try:
        kid, key = new_key(a.path, key_id=a.id, force=a.force)
    except (KeyFileError, OSError) as e:
        print(f"rths key new: {e}", file=sys.stderr)
        return 2
    print(f"wrote {a.path}: key id {kid}, fingerprint {fingerprint(key)} (mode 0600)")
    return 0


def _cmd_install(a) -> int:
    try:
        dest = install_key(a.path, a.target_dir)
        kid, key = load_key(dest)
    except (KeyFileError, OSError) as e:
        print(f"rths key install: {e}", file=sys.stderr)
        return 2
    print(f"installed {dest}: key id {kid}, fingerprint {fingerprint(key)}; "
          f"start the target with --key {dest}")
    return 0


def _cmd_show(a) -> int:
    try:
        kid, key = load_key(a.path)
    except KeyFileError as e:
        print(f"rths key show: {e}", file=sys.stderr)
        return 2
    print(f"{a.path}: key id {kid}, fingerprint {fingerprint(key)}")
    return 0


def register(subparsers) -> None:
    """Register `rths key new|install|show` on an argparse subparsers object."""
    k = subparsers.add_parser("key", help="link authentication keys (new, install, show)",
                              description="Create and install the HMAC-SHA256 key that "
                                          "authenticates host -> target messages (docs/security.md).")
    ks = k.add_subparsers(dest="key_cmd", metavar="ACTION")
    k.set_defaults(func=lambda a: (k.print_help(), 2)[1])
    n = ks.add_parser("new", help="create a new random key file (mode 0600)")
    n.add_argument("path")
    n.add_argument("--id", type=int, help="key id 1..2^32-1 (default: from the key's SHA-256)")
    n.add_argument("--force", action="store_true", help="replace an existing file")
    n.set_defaults(func=_cmd_new)
    i = ks.add_parser("install", help="copy a key file into the target's key folder (mode 0600)")
    i.add_argument("path")
    i.add_argument("--target-dir", required=True, help="folder on the target, e.g. /etc/rths")
    i.set_defaults(func=_cmd_install)
    s = ks.add_parser("show", help="key id and fingerprint (never the key)")
    s.add_argument("path")
    s.set_defaults(func=_cmd_show)
