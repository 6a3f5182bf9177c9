"""Link keys: the 32-byte HMAC-SHA256 secret shared by the host and rths-target.

Key file (text, one line besides '#' comments; the target parses the same format):

    rths-key-v1 <key id, decimal 1..2^32-1> <64 hex digits>

The file must be a regular file owned by the user that reads it with mode 0600 or
stricter, in a folder that neither the group nor others can write to; both the host
(load_key) and the target (--key) refuse anything else (a FIFO is refused without
waiting for a writer).  No function here prints or logs a key byte.

Which key the CLI uses (find_key): --key FILE, else $RTHS_KEY, else the per-user default
$XDG_CONFIG_HOME/rths/link.key (~/.config/rths/link.key) when it exists.

    rths key new PATH [--id N] [--force]        create a new random key (mode 0600)
    rths key install PATH --target-dir DIR      copy it to DIR/key (mode 0600)
    rths key show PATH                          key id and fingerprint, never the key

See docs/security.md (key provisioning and rotation).
"""
from __future__ import annotations

import hashlib
import os
import re
import secrets
import stat
from pathlib import Path

KEY_BYTES = 32
TAG = "rths-key-v1"
INSTALL_NAME = "key"  # DIR/key: /etc/rths/key is what rths-target.service passes
_LINE = re.compile(r"^\s*rths-key-v1[ \t]+(\d{1,10})[ \t]+([0-9a-fA-F]{64})[ \t\r]*$")


class KeyFileError(ValueError):
    """A key file is missing, malformed, or readable by others."""


ENV = "RTHS_KEY"


def default_key_path() -> Path:
    """The per-user default key file: $XDG_CONFIG_HOME/rths/link.key (~/.config/...)."""
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "rths" / "link.key"


def find_key(explicit=None) -> tuple[Path | None, str]:
    """(key file, where it came from) in the CLI's lookup order: --key, $RTHS_KEY, the
    per-user default (only if it exists); (None, "none") when there is no key."""
    if explicit:
        return Path(explicit).expanduser(), "--key"
    env = os.environ.get(ENV)
    if env:
        return Path(env).expanduser(), f"${ENV}"
    d = default_key_path()
    if os.path.lexists(d):
        return d, str(d)
    return None, "none"


def default_key_id(key: bytes) -> int:
    """The first 4 bytes of SHA-256(key) as an id (never 0): a new key gets a new id."""
    v = int.from_bytes(hashlib.sha256(key).digest()[:4], "big")
    return v or 1


def fingerprint(key: bytes) -> str:
    """Short public identification of a key (SHA-256 prefix), safe to print."""
    return hashlib.sha256(b"rths-key-fingerprint" + key).hexdigest()[:16]


def format_key(key_id: int, key: bytes) -> str:
    return (f"# rths link key (HMAC-SHA256): keep private, mode 0600; docs/security.md\n"
            f"{TAG} {key_id} {key.hex()}\n")


def parse_key(text: str) -> tuple[int, bytes]:
    found = None
    for ln in text.splitlines():
        s = ln.strip()
        if not s or s.startswith("#"):
            continue
        m = _LINE.match(ln)
        if found is not None or not m or not 0 < int(m.group(1)) <= 0xFFFFFFFF:
            raise KeyFileError(f"not a key file (expected one line '{TAG} ID HEX64')")
        found = (int(m.group(1)), bytes.fromhex(m.group(2)))
    if found is None:
        raise KeyFileError(f"no '{TAG}' line")
    return found


def _write_private(path: Path, text: str, *, force: bool) -> None:
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    if force and path.exists():
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
        fd = os.open(tmp, flags, 0o600)
        try:
            os.write(fd, text.encode())
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)  # atomic: never a half-written key
        return
    fd = os.open(path, flags, 0o600)
    try:
        os.write(fd, text.encode())
        os.fsync(fd)
    finally:
        os.close(fd)


def new_key(path, *, key_id: int | None = None, force: bool = False) -> tuple[int, bytes]:
    """Create a new random key file (mode 0600; refuses to overwrite unless force)."""
    path = Path(path)
    key = secrets.token_bytes(KEY_BYTES)
    kid = default_key_id(key) if key_id is None else int(key_id)
    if not 0 < kid <= 0xFFFFFFFF:
        raise KeyFileError("key id must be 1 .. 2^32-1")
    if path.exists() and not force:
        raise KeyFileError(f"{path} exists (use --force to replace it)")
    if not path.parent.exists():          # e.g. ~/.config/rths: created private
        path.parent.mkdir(mode=0o700, parents=True)
    _write_private(path, format_key(kid, key), force=force)
    return kid, key


def check_private(path) -> os.stat_result:
    """Raise KeyFileError unless path is a regular file of ours with mode 0600 or stricter."""
    path = Path(path)
    try:
        st = os.stat(path, follow_symlinks=False)
    except OSError as e:
        raise KeyFileError(f"cannot read {path}: {e.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise KeyFileError(f"{path} is not a regular file")
    if st.st_uid != os.geteuid():
        raise KeyFileError(f"{path} is owned by uid {st.st_uid}, not by this user: refused")
    if st.st_mode & 0o077:
        raise KeyFileError(f"{path} has mode {stat.S_IMODE(st.st_mode):04o}: group/others can "
                           f"access it; refused (chmod 600 {path})")
    _check_folder(path)
    return st


def _check_folder(path: Path) -> None:
    """Refuse a key in a folder the group or others can write to (they could swap it)."""
    d = path.parent if str(path.parent) else Path(".")
    try:
        mode = os.stat(d).st_mode
    except OSError:
        return
    if mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise KeyFileError(f"{path} is in folder {d} with mode {stat.S_IMODE(mode):04o}: group/others "
                           f"can write there and replace the key; refused (chmod go-w {d}, or keep "
                           "the key in a private folder)")


def load_key(path) -> tuple[int, bytes]:
    """(key id, 32-byte key) of a key file, after the permission check (repeated with
    fstat on the opened file: O_NONBLOCK, O_NOFOLLOW, so nothing can block or swap it)."""
    path = Path(path)
    check_private(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0) | os.O_CLOEXEC)
    except OSError as e:
        raise KeyFileError(f"cannot read {path}: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_uid != os.geteuid() or st.st_mode & 0o077:
            raise KeyFileError(f"{path} changed while it was opened: refused")
        if st.st_size > 4096:
            raise KeyFileError(f"{path}: {st.st_size} bytes, not a key file")
        raw = os.read(fd, 4097)
    finally:
        os.close(fd)
    try:
        return parse_key(raw.decode())
    except UnicodeDecodeError:
        raise KeyFileError(f"{path}: not a text key file") from None
    except KeyFileError as e:
        raise KeyFileError(f"{path}: {e}") from None


def install_key(path, target_dir, *, name: str = INSTALL_NAME, force: bool = True) -> Path:
    """Copy a key file into target_dir (created 0700 if missing) as `name`, mode 0600,
    owned by the current user; returns the installed path."""
    kid, key = load_key(path)
    d = Path(target_dir)
    d.mkdir(mode=0o700, parents=True, exist_ok=True)
    dest = d / name
    _write_private(dest, format_key(kid, key), force=force)
    check_private(dest)
    return dest
