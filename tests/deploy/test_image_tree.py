"""The target image's root tree (issue 18 item 4, the check that fits in `make test`):
deploy/image.sh --tree-only builds what `make image` writes to the disk image, a
bookworm root (cached tarball keyed by deploy/image-packages.txt) with Debian's
PREEMPT_RT kernel, systemd-boot's EFI loader, rths-target's .deb installed with apt and
the services enabled, and the first-boot setup. The full disk image (`make image`) and
its boot in qemu are documented in docs/target-pc.md and measured in docs/benchmarks.md.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import time

import pytest

from deploy_support import BUILD, EX_TEMPFAIL, ROOT, record_time, require_disk_space, require_tools


@pytest.fixture(scope="module")
def tree(packages):
    require_tools("mmdebstrap", "unshare", "chroot")
    require_disk_space()
    out = BUILD / "deploy" / "image-tree"
    t0 = time.monotonic()
    r = subprocess.run([str(ROOT / "deploy/image.sh"), "--tree-only", str(packages.deb.parent), str(out),
                        packages.deb_version], cwd=ROOT, capture_output=True, text=True, timeout=3600)
    if r.returncode == EX_TEMPFAIL:
        pytest.skip(f"SKIPPED: the Debian package registry cannot be reached: {r.stderr[-300:]}")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    record_time("image root tree (base tarball cached after the first build)", time.monotonic() - t0)
    info = dict(ln.split(" ", 1) for ln in (out / "tree.info").read_text().splitlines())
    yield out / "root", info, packages
    shutil.rmtree(out, ignore_errors=True)


def test_tree_has_the_preempt_rt_kernel(tree):
    root, info, _ = tree
    k = info["kernel"]
    assert k.endswith("-rt-amd64")
    cfg = (root / "boot" / f"config-{k}").read_text()
    assert re.search(r"^CONFIG_PREEMPT_RT=y$", cfg, re.M)
    assert (root / "boot" / f"vmlinuz-{k}").stat().st_size > 5e6
    assert (root / "boot" / f"initrd.img-{k}").stat().st_size > 5e6
    assert (root / "lib" / "modules" / k / "modules.dep").exists()
    assert (root / "usr/lib/systemd/boot/efi/systemd-bootx64.efi").exists()


def test_tree_has_the_package_and_its_binary(tree):
    root, _, packages = tree
    status = (root / "var/lib/dpkg/status").read_text()
    block = re.search(r"^Package: rths-target\n(.*?)\n\n", status, re.M | re.S).group(1)
    assert "Status: install ok installed" in block
    assert f"Version: {packages.deb_version}" in block
    tar = subprocess.run(["dpkg-deb", "--fsys-tarfile", str(packages.deb)], capture_output=True, check=True).stdout
    binary = subprocess.run(["tar", "-xO", "./usr/bin/rths-target"], input=tar, capture_output=True,
                            check=True).stdout
    assert (root / "usr/bin/rths-target").read_bytes() == binary


def test_services_enabled(tree):
    root, _, _ = tree
    wants = {p.name for p in (root / "etc/systemd/system/multi-user.target.wants").iterdir()}
    for unit in ("rths-target.service", "rths-target-keygen.service", "rths-firstboot.service",
                 "ssh.service", "systemd-networkd.service"):
        assert unit in wants, (unit, sorted(wants))
    assert (root / "etc/systemd/system/rths-firstboot.service").exists()
    assert (root / "etc/systemd/network/50-rths-lab.network").exists()
    assert (root / "etc/kernel/postinst.d/zz-rths-esp").exists()


def test_per_copy_identity_left_to_the_first_boot(tree):
    root, info, _ = tree
    assert (root / "etc/machine-id").read_text() == ""
    assert not list((root / "etc/ssh").glob("ssh_host_*"))
    assert not (root / "etc/rths/keys/key").exists()  # rths-target-keygen.service makes it
    shadow = (root / "etc/shadow").read_text()
    assert re.search(r"^root:!", shadow, re.M)  # locked: authorized_keys or a one-time password
    fstab = (root / "etc/fstab").read_text()
    assert f"UUID={info['root_uuid']}  /  " in fstab and f"UUID={info['esp_uuid']}   /boot/efi" in fstab
    conf = (root / "etc/rths/rths-target.conf").read_text()
    assert "RTHS_LCM_URL=udpm://239.255.76.67:7667?ttl=0\n" in conf  # loopback only until the lab sets ttl=1
    for script in ("usr/local/sbin/rths-firstboot", "etc/kernel/postinst.d/zz-rths-esp"):
        subprocess.run(["sh", "-n", str(root / script)], check=True)
