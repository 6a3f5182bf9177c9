"""`make deb` and `make wheel` (issue 18 item 1): what the packages hold, how they are
built, and that lintian has nothing to say that is not explained.
"""
from __future__ import annotations

import os
import re
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))
from rths import keys  # noqa: E402


def sh(*cmd, **kw):
    return subprocess.run(list(map(str, cmd)), capture_output=True, text=True, check=True, **kw).stdout


def deb_field(deb, name):
    return sh("dpkg-deb", "-f", deb, name).strip()


def deb_file(deb, path):
    """One file of the package's data archive (dpkg-deb --fsys-tarfile | tar -xO)."""
    tar = subprocess.run(["dpkg-deb", "--fsys-tarfile", str(deb)], capture_output=True, check=True).stdout
    return subprocess.run(["tar", "-xO", "." + path], input=tar, capture_output=True, check=True).stdout


def test_deb_metadata_versioned_from_git(packages):
    d = packages.deb
    assert deb_field(d, "Package") == "rths-target"
    assert deb_field(d, "Version") == packages.deb_version
    assert d.name == f"rths-target_{packages.deb_version}_amd64.deb"
    dep = deb_field(d, "Depends")
    # dpkg-shlibdeps found exactly the shared libraries the binary needs
    assert re.search(r"\blibc6 \(>= [\d.]+\)", dep) and re.search(r"\blibsodium23\b", dep), dep
    assert "systemd | systemd-standalone-sysusers | systemd-sysusers" in dep, dep  # dh_installsysusers
    assert "glib" not in dep and "lcm" not in dep  # linked statically, declared in Built-Using
    assert re.search(r"glib2\.0 \(= .+\), pcre2 \(= .+\)", deb_field(d, "Built-Using"))


def test_deb_contents(packages):
    listing = sh("dpkg-deb", "-c", packages.deb)
    files = {ln.split()[-1].lstrip(".") for ln in listing.splitlines()}
    for f in ["/usr/bin/rths-target", "/lib/systemd/system/rths-target.service",
              "/lib/systemd/system/rths-target-keygen.service", "/usr/lib/sysusers.d/rths-target.conf",
              "/usr/lib/tmpfiles.d/rths-target.conf", "/etc/rths/rths-target.conf",
              "/usr/libexec/rths-target/rths-target-keygen", "/usr/share/man/man1/rths-target.1.gz",
              "/usr/share/doc/rths-target/copyright", "/usr/share/doc/rths-target/target-pc.md.gz"]:
        assert f in files, f
    ctl = sh("dpkg-deb", "-I", packages.deb, "conffiles")
    assert ctl.split() == ["/etc/rths/rths-target.conf"]
    assert deb_file(packages.deb, "/usr/lib/sysusers.d/rths-target.conf").decode().count("\nu rths ") == 1
    assert "d /etc/rths/keys 0700 rths rths -" in deb_file(packages.deb, "/usr/lib/tmpfiles.d/rths-target.conf").decode()
    postinst = sh("dpkg-deb", "-I", packages.deb, "postinst")
    # the user exists before the key directory it owns is made
    assert postinst.index("systemd-sysusers") < postinst.index("systemd-tmpfiles")


def test_unit_runs_as_rths_with_rt_limits_and_the_configuration(packages):
    unit = deb_file(packages.deb, "/lib/systemd/system/rths-target.service").decode()
    assert unit == (ROOT / "firmware/target/rths-target.service").read_text()
    for line in ["User=rths", "LimitRTPRIO=99", "LimitMEMLOCK=infinity",
                 "EnvironmentFile=/etc/rths/rths-target.conf", "ConditionPathExists=/etc/rths/keys/key",
                 "RestartPreventExitStatus=2 3", "KillSignal=SIGTERM"]:
        assert re.search(rf"^{re.escape(line)}$", unit, re.M), line
    exec_start = re.search(r"^ExecStart=((?:.*\\\n)*.*)$", unit, re.M).group(1).replace("\\\n", " ")
    assert exec_start.split()[0] == "/usr/bin/rths-target"
    assert "--cpu ${RTHS_CPU}" in exec_start and "--key /etc/rths/keys/key" in exec_start
    # every variable the unit uses is set by the shipped configuration, with a value the
    # target's own option parser accepts (the --check parser reads the same file)
    conf = deb_file(packages.deb, "/etc/rths/rths-target.conf").decode()
    assert conf == (ROOT / "deploy/rths-target.conf").read_text()
    values = dict(re.findall(r"^(RTHS_\w+)=(.*)$", conf, re.M))
    used = set(re.findall(r"\$\{?(RTHS_\w+)\}?", exec_start))
    assert used <= set(values), used - set(values)
    assert all(values[v] for v in used - {"RTHS_OPTIONS"}), values


def test_man_page_from_help(packages):
    import gzip
    man = gzip.decompress(deb_file(packages.deb, "/usr/share/man/man1/rths-target.1.gz")).decode()
    help_text = sh(packages.obj / "bin" / "rths-target", "--help")
    opts = re.findall(r"^  (--[a-z-]+)", help_text, re.M)
    assert len(opts) >= 10 and "--check" in opts and "--version" in opts
    for o in opts:  # help2man turns every option of --help into the page
        assert o.replace("-", r"\-") in man, o
    assert packages.deb_version in man
    assert "/etc/rths/keys/key" in man  # debian/rths-target.h2m FILES section


def test_lintian_clean_or_explained(packages):
    tags = re.findall(r"^([EWIPXO]): rths-target(?: \w+)?: (\S+)", packages.lintian, re.M)
    unexplained = [(lv, t) for lv, t in tags if lv != "O"]
    assert unexplained == [], packages.lintian
    overrides = (ROOT / "debian/rths-target.lintian-overrides").read_text()
    comments = [ln for ln in overrides.splitlines() if ln.startswith("#")]
    for _, t in tags:  # an overridden tag is there on purpose, and says why
        assert t in overrides and len(comments) >= 2, t


def test_binary_portable_and_hardened(packages):
    """The packaged code is built with Debian's flags: no -march=native (it runs on any
    x86-64 PC), stack protector, fortify, full RELRO; the .deb's copy is stripped."""
    b = packages.obj / "bin" / "rths-target"
    producers = sh("readelf", "--debug-dump=info", b)
    prod = set(re.findall(r"DW_AT_producer\s*:\s*(?:\(indirect string[^)]*\):\s*)?(.*)", producers))
    ours = [p for p in prod if "-fstack-protector-strong" in p]
    assert ours, "no object built with the package flags"
    assert not any("march=native" in p for p in prod)
    dyn = sh("readelf", "-d", "-l", b)
    assert "BIND_NOW" in dyn and "GNU_RELRO" in dyn
    assert sh("readelf", "-S", b).count(".debug_info") == 1
    installed = deb_file(packages.deb, "/usr/bin/rths-target")
    assert len(installed) < b.stat().st_size / 3  # stripped by dh_strip


def test_version_option(packages):
    out = sh(packages.obj / "bin" / "rths-target", "--version")
    assert out == f"rths-target {packages.deb_version}\n"


def test_wheel_bundles_what_the_host_reads(packages):
    w = packages.wheel
    assert w.name == f"rths-{packages.pep440}-py3-none-linux_x86_64.whl"
    z = zipfile.ZipFile(w)
    names = set(z.namelist())
    b = "rths/_bundle/"
    manifest = [ln for ln in z.read(b + "MANIFEST").decode().splitlines() if not ln.startswith("#")]
    assert set(b + m for m in manifest) == {n for n in names if n.startswith(b)} - {b + "MANIFEST"}
    java = ["build/gen/java/rths_lcm.jar"] if (ROOT / "build/gen/java/rths_lcm.jar").exists() else []
    assert sorted(manifest) == java + ["build/gen/python/rths_lcm/" + f.name for f in
                                       sorted((ROOT / "build/gen/python/rths_lcm").glob("*.py"))] + \
        ["build/lib/librthssil.so"]
    # the monitor's page ships as package data (host/pyproject.toml), beside the bundle
    if (ROOT / "host/rths/monitor/static/vendor/uPlot.iife.min.js").exists():
        for a in ("index.html", "monitor.js", "monitor.css", "vendor/uPlot.iife.min.js", "vendor/uPlot.min.css"):
            assert f"rths/monitor/static/{a}" in names, a
    for f in (ROOT / "build/gen/python/rths_lcm").glob("*.py"):
        assert z.read(f"{b}build/gen/python/rths_lcm/{f.name}") == f.read_bytes(), f.name
    meta = z.read(f"rths-{packages.pep440}.dist-info/METADATA").decode()
    assert f"\nVersion: {packages.pep440}\n" in meta
    init = z.read("rths/__init__.py").decode()
    assert f'__version__ = "{packages.pep440}"' in init
    ep = z.read(f"rths-{packages.pep440}.dist-info/entry_points.txt").decode()
    assert "rths = rths.cli:main" in ep


def test_wheel_sil_library_needs_only_libc(packages, tmp_path):
    """SUNDIALS is linked into the bundled librthssil.so (Debian's PIC static archives)
    with its symbols hidden: the library needs libc and libm, nothing else."""
    z = zipfile.ZipFile(packages.wheel)
    so = tmp_path / "librthssil.so"
    so.write_bytes(z.read("rths/_bundle/build/lib/librthssil.so"))
    needed = set(re.findall(r"\(NEEDED\).*\[(.+)\]", sh("readelf", "-d", so)))
    assert needed <= {"libc.so.6", "libm.so.6", "ld-linux-x86-64.so.2", "libgcc_s.so.1"}, needed
    syms = sh("nm", "-D", "--defined-only", so)
    assert "rths_sil_create" in syms and "rths_sil_run" in syms
    assert not re.search(r" T (CVode|N_V|SUNMat|SUNLin)", syms)  # SUNDIALS is not exported


def test_wheel_finds_its_bundle(packages, tmp_path):
    """Installed (pip --target, run from elsewhere), the package uses its bundled copies,
    not the repository's: library, generated types, channel table."""
    t = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(t),
                    str(packages.wheel)], check=True, capture_output=True)
    code = ("import rths, rths.sil as s, rths._paths as p, rths.link._gen as g, rths.channels as c, "
            "rths.link.client as lc\n"
            "print(rths.__version__); print(p.root()); print(s.library()._name); print(g.gen_dir()); "
            "print(len(c.names()), len(lc.CHANNELS), c.names()[:2])")
    env = {k: v for k, v in os.environ.items() if not k.startswith("RTHS_")}
    env["PYTHONPATH"] = str(t)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=tmp_path, check=True).stdout.splitlines()
    bundle = t / "rths" / "_bundle"
    assert out[0] == packages.pep440
    assert out[1:4] == [str(bundle), str(bundle / "build/lib/librthssil.so"), str(bundle / "build/gen/python")]
    # the channel table (rths._schema) is the source tree's
    from rths import channels
    n = len(channels.names())
    assert out[4] == f"{n} {len(channels.names())} {channels.names()[:2]}"


def test_keygen_writes_what_the_host_reads(tmp_path):
    """deploy/rths-target-keygen (the first-boot key) against host/rths/keys.py: the
    same file format, key id rule and fingerprint; mode 0600 in a 0700 directory; a
    second run keeps the key."""
    d = tmp_path / "keys"
    out = sh(ROOT / "deploy/rths-target-keygen", d)
    key_id, key = keys.load_key(d / "key")
    m = re.search(r"key id (\d+), fingerprint ([0-9a-f]{16})", out)
    assert int(m.group(1)) == key_id == keys.default_key_id(key)
    assert m.group(2) == keys.fingerprint(key)
    assert len(key) == keys.KEY_BYTES
    assert stat.S_IMODE((d / "key").stat().st_mode) == 0o600
    assert stat.S_IMODE(d.stat().st_mode) == 0o700
    before = (d / "key").read_bytes()
    assert "nothing to do" in sh(ROOT / "deploy/rths-target-keygen", d)
    assert (d / "key").read_bytes() == before
    d2 = tmp_path / "keys2"
    sh(ROOT / "deploy/rths-target-keygen", d2)
    assert keys.load_key(d2 / "key")[1] != key  # random, not derived
