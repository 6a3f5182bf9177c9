"""Clean-Debian proof (issue 18 item 2): a minimal Debian bookworm root made by
mmdebstrap (variant apt: essential packages + apt, and python3-venv for the wheel),
the .deb installed with apt inside it, so its dependencies come from the Debian
registry and not from this machine, then rths-target run there (chroot); the wheel
installed with pip into a fresh venv there (its dependencies from PyPI) and a SIL
run on a scenario, so the bundled C library is proven on a clean system.

The root tarball is cached in build/deploy-cache/ keyed by its package list
(deploy/rootfs.sh); apt's and pip's downloads are cached there too. Skipped, with
the reason, only when the Debian registry cannot be reached.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from deploy_support import BUILD, ROOT, record_time, require_disk_space, require_tools, rootfs

BASE_PKGS = "ca-certificates,python3,python3-venv"
SCENARIO = ROOT / "hil" / "scenarios" / "seed002_free_vibration.toml"
NET = re.compile(r"Could not resolve|Temporary failure resolving|Failed to fetch|Network is unreachable|"
                 r"Unable to connect|Connection (timed out|refused|failed)")


@pytest.fixture(scope="module")
def clean(packages):
    require_tools("mmdebstrap", "unshare", "chroot")
    free = require_disk_space()
    t0 = time.monotonic()
    tar = rootfs("base", "clean", "apt", BASE_PKGS).stdout.strip()
    record_time("clean root tarball (cached after the first build)", time.monotonic() - t0)
    root = BUILD / "deploy" / "clean-root"
    rootfs("unpack", tar, str(root))
    for f in (packages.deb, packages.wheel, SCENARIO):
        shutil.copy(f, root / "tmp")
    steps = {}

    def run(name, cmd, timeout=1800):
        t = time.monotonic()
        r = rootfs("run", str(root), cmd, timeout=timeout, check=False)
        steps[name] = SimpleNamespace(rc=r.returncode, out=r.stdout + r.stderr, seconds=time.monotonic() - t)
        return steps[name]

    up = run("update", "apt-get update")
    if up.rc != 0:
        if NET.search(up.out):
            pytest.skip(f"SKIPPED: the Debian package registry cannot be reached: {up.out[-300:]}")
        pytest.fail(f"apt-get update failed in the clean root:\n{up.out[-2000:]}")
    run("before", "dpkg-query -W -f='${Package} ${Status}\\n' libsodium23 systemd python3-numpy 2>&1; true")
    run("install", f"apt-get install -y --no-install-recommends /tmp/{packages.deb.name}")
    run("policy", "apt-cache policy libsodium23 systemd")
    run("version", "rths-target --version")
    run("check", "rths-target --check --check-seconds 1")
    run("status", "dpkg-query -W -f='${Version} ${Status}\\n' rths-target")
    run("user", "getent passwd rths; stat -c '%a %U:%G %n' /etc/rths /etc/rths/keys /etc/rths/rths-target.conf; "
                "ls /etc/systemd/system/multi-user.target.wants/")
    run("verify", "systemd-analyze verify --man=no rths-target.service rths-target-keygen.service 2>&1; echo rc=$?")
    run("keygen", "/usr/libexec/rths-target/rths-target-keygen && stat -c '%a %U:%G' /etc/rths/keys/key")
    run("venv", f"python3 -m venv /opt/rths && /opt/rths/bin/pip install -q /tmp/{packages.wheel.name}")
    run("rths-version", "/opt/rths/bin/rths --version")
    run("keyshow", "runuser -u rths -- /opt/rths/bin/rths key show /etc/rths/keys/key")
    run("ldd", "ldd /opt/rths/lib/python3*/site-packages/rths/_bundle/build/lib/librthssil.so")
    run("sundials", "dpkg-query -W 'libsundials*' 2>&1; true")
    run("sil", f"cd /tmp && /opt/rths/bin/rths sil /tmp/{SCENARIO.name} -o /tmp/run.h5")
    total = sum(s.seconds for s in steps.values())
    record_time(f"clean-Debian chroot steps ({free:.0f} GiB free)", total)
    for k, s in steps.items():
        record_time(f"  chroot step {k}", s.seconds)
    yield SimpleNamespace(root=root, steps=steps, packages=packages)
    shutil.rmtree(root, ignore_errors=True)


def ok(s):
    assert s.rc == 0, s.out[-3000:]
    return s.out


def test_deb_installs_with_dependencies_from_debian(clean):
    before = clean.steps["before"].out
    assert "libsodium23 install ok installed" not in before  # not there: apt must fetch it
    out = ok(clean.steps["install"])
    assert "Setting up libsodium23" in out and "Setting up systemd " in out
    # the installed versions are the Debian archive's (an origin with priority 500 in
    # the root's sources, which are this machine's Debian mirror), not a local file
    pol = ok(clean.steps["policy"])
    for dep in ("libsodium23", "systemd"):
        block = pol.split(f"{dep}:", 1)[1]
        inst = re.search(r"Installed: (\S+)", block).group(1)
        assert re.search(rf"\*\*\* {re.escape(inst)} 500\n\s+500 \S+://", block), block
    st = ok(clean.steps["status"]).strip()
    assert st == f"{clean.packages.deb_version} install ok installed"


def test_target_runs_in_the_clean_root(clean):
    assert ok(clean.steps["version"]).strip() == f"rths-target {clean.packages.deb_version}"
    s = clean.steps["check"]
    assert s.rc in (0, 1), s.out
    assert "settings      /etc/rths/rths-target.conf; RT CPU 1, SCHED_FIFO priority 80" in s.out
    for item in ("kernel", "isolation", "governor", "clocksource", "sched-fifo", "mlock", "irq-affinity",
                 "latency"):
        assert re.search(rf"^(PASS|WARN|FAIL)  {item} ", s.out, re.M), item
    assert re.search(r"^summary: \d+ PASS, \d+ WARN, \d+ FAIL", s.out, re.M)


def test_service_user_key_directory_and_units(clean):
    out = ok(clean.steps["user"])
    assert re.search(r"^rths:x:\d+:\d+:[^:]*:/:/usr/sbin/nologin$", out, re.M)
    assert "755 root:root /etc/rths\n" in out
    assert "700 rths:rths /etc/rths/keys\n" in out
    assert "644 root:root /etc/rths/rths-target.conf\n" in out
    assert "rths-target.service" in out and "rths-target-keygen.service" in out  # enabled
    v = clean.steps["verify"].out
    assert v.strip().endswith("rc=0"), v
    assert "rths-target" not in v.replace("rc=0", ""), v  # systemd finds nothing to say about our units


def test_first_boot_key_is_the_services_and_the_hosts(clean):
    out = ok(clean.steps["keygen"])
    m = re.search(r"key id (\d+), fingerprint ([0-9a-f]{16})", out)
    assert out.strip().endswith("600 rths:rths")
    # the host tool of the wheel, run as the service user, reads the same key
    show = ok(clean.steps["keyshow"])
    assert f"key id {m.group(1)}, fingerprint {m.group(2)}" in show


def test_wheel_in_a_fresh_venv(clean):
    ok(clean.steps["venv"])
    assert ok(clean.steps["rths-version"]).strip() == f"rths {clean.packages.pep440}"
    ldd = ok(clean.steps["ldd"])
    assert "not found" not in ldd
    assert "sundials" not in ldd  # linked in; and no libsundials package in the root:
    assert "no packages found matching libsundials" in clean.steps["sundials"].out


def test_sil_run_in_the_clean_root_matches_this_machine(clean, tmp_path):
    out = ok(clean.steps["sil"])
    assert "final state DONE, fault 0" in out and "lost 0" in out
    # the same scenario on this machine's editable install (-march=native build):
    # the portable package build gives the same run (tolerance: FMA contraction and
    # vectorisation differ between the two builds)
    here = tmp_path / "here.h5"
    r = subprocess.run([sys.executable, "-m", "rths.cli", "sil", str(SCENARIO), "-o", str(here)],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    import h5py
    with h5py.File(clean.root / "tmp" / "run.h5") as a, h5py.File(here) as b:
        names = sorted(a["channels"])
        assert names == sorted(b["channels"])
        for n in names:
            x, y = a["channels"][n][()], b["channels"][n][()]
            scale = max(np.max(np.abs(y)), 1e-300)
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-9 * scale, err_msg=n)
