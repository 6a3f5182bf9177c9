#!/usr/bin/env bash
# deploy/image.sh [--tree-only] DEBDIR OUT VERSION -- the bootable target image
# (make image; make image-tree builds and checks the root tree only).
#
#   root tree  a Debian bookworm root (deploy/rootfs.sh, cached tarball keyed by
#              deploy/image-packages.txt: systemd, the PREEMPT_RT kernel
#              linux-image-rt-amd64, systemd-boot's EFI binary, ssh, rt-tests, ...),
#              rths-target's .deb installed with apt (service and first-boot key
#              enabled), the first-boot setup (deploy/image/rths-firstboot), networkd
#              with the lab network file, LCM as the package sets it (ttl=0).
#   disk image OUT/rths-target-VERSION.img: GPT, an EFI system partition (FAT32,
#              256 MiB: systemd-boot as the removable-media loader EFI/BOOT/BOOTX64.EFI,
#              the kernel, the initramfs, loader/entries/rths.conf, the lab folder rths/)
#              and the root partition (ext4, made from the tree with mkfs.ext4 -d; grown
#              to the disk at first boot). No loop device, no mount: mkfs -d and mtools.
# UEFI boot; Secure Boot must be off (bookworm's systemd-boot is not signed).
set -euo pipefail
cd "$(dirname "$0")/.."
tree_only=0
if [ "${1:-}" = "--tree-only" ]; then tree_only=1; shift; fi
debdir=$1 out=$2 ver=$3
deb=$(ls "$debdir"/rths-target_*.deb | head -1)
t0=$(date +%s)
pkgs=$(grep -v '^#' deploy/image-packages.txt | grep . | paste -sd, -)
tar=$(deploy/rootfs.sh base image minbase "$pkgs")   # exit 75: Debian unreachable
tree=$out/root
mkdir -p "$out"
deploy/rootfs.sh unpack "$tar" "$tree"
echo "image: root tree from $tar ($(( $(date +%s) - t0 )) s)" >&2

root_uuid=$(cat /proc/sys/kernel/random/uuid)
esp_id=$(od -An -N4 -tx1 /dev/urandom | tr -d ' \n' | tr a-f A-F)
esp_uuid="${esp_id:0:4}-${esp_id:4:4}"

# ---- the tree: the package with apt, then the image's own files ----
cp "$deb" "$tree/tmp/"
install -m 0755 deploy/image/rths-firstboot "$tree/usr/local/sbin/rths-firstboot"
install -m 0644 deploy/image/rths-firstboot.service "$tree/etc/systemd/system/rths-firstboot.service"
install -m 0644 deploy/image/50-rths-lab.network "$tree/etc/systemd/network/50-rths-lab.network"
install -D -m 0755 deploy/image/rths-esp-kernel "$tree/etc/kernel/postinst.d/zz-rths-esp"
install -D -m 0755 deploy/image/rths-esp-kernel "$tree/etc/initramfs/post-update.d/rths-esp"
cat > "$tree/etc/fstab" <<EOT
# the RTHS target image (deploy/image.sh)
UUID=$root_uuid  /          ext4  errors=remount-ro  0 1
UUID=$esp_uuid   /boot/efi  vfat  umask=0077,nofail  0 2
EOT
mkdir -p "$tree/boot/efi"
echo rths-target > "$tree/etc/hostname"
printf '127.0.0.1\tlocalhost\n127.0.1.1\trths-target\n::1\tlocalhost ip6-localhost ip6-loopback\n' > "$tree/etc/hosts"
deploy/rootfs.sh run "$tree" "
  set -e
  apt-get update -qq
  apt-get install -y -q --no-install-recommends /tmp/$(basename "$deb")
  rm -f /tmp/$(basename "$deb")
  # LCM stays the package's loopback-only default (ttl=0); the lab sets ttl=1 for its
  # dedicated host network in /etc/rths/rths-target.conf (docs/target-pc.md)
  systemctl enable rths-firstboot.service systemd-networkd.service ssh.service rths-target.service \
    rths-target-keygen.service
  # no periodic background jobs on a real-time target (a lab runs them between tests)
  for t in apt-daily.timer apt-daily-upgrade.timer fstrim.timer e2scrub_all.timer man-db.timer; do
    systemctl mask \$t >/dev/null 2>&1 || true
  done
  passwd -l root >/dev/null
  # per-copy identity is made at first boot: machine id, SSH host keys, link key
  rm -f /etc/ssh/ssh_host_*
  : > /etc/machine-id
  rm -f /var/lib/dbus/machine-id
  apt-get clean
  rm -rf /var/lib/apt/lists/* /tmp/* /var/tmp/*
" > "$out/tree.log" 2>&1 || { tail -30 "$out/tree.log" >&2; echo "image: tree setup failed ($out/tree.log)" >&2; exit 1; }
kver=$(ls "$tree"/boot/vmlinuz-*-rt-amd64 | sed 's|.*/vmlinuz-||' | sort -V | tail -1)
[ -n "$kver" ] && [ -f "$tree/boot/initrd.img-$kver" ] || { echo "image: no RT kernel/initrd in the tree" >&2; exit 1; }
{
  echo "version $ver"
  echo "kernel $kver"
  echo "root_uuid $root_uuid"
  echo "esp_uuid $esp_uuid"
  echo "tarball $tar"
} > "$out/tree.info"
echo "image: tree $tree ($(du -sm "$tree" | cut -f1) MiB, kernel $kver, $(( $(date +%s) - t0 )) s)" >&2
[ "$tree_only" = 1 ] && exit 0

# ---- the EFI system partition ----
esp_mib=256
esp=$out/esp.img
rm -f "$esp"
mkfs.vfat -C -F 32 -n RTHS-EFI -i "$esp_id" "$esp" $((esp_mib * 1024)) >/dev/null
export MTOOLS_SKIP_CHECK=1
mmd -i "$esp" ::/EFI ::/EFI/BOOT ::/loader ::/loader/entries ::/rths
mcopy -i "$esp" "$tree/usr/lib/systemd/boot/efi/systemd-bootx64.efi" ::/EFI/BOOT/BOOTX64.EFI
mcopy -i "$esp" "$tree/boot/vmlinuz-$kver" ::/vmlinuz
mcopy -i "$esp" "$tree/boot/initrd.img-$kver" ::/initrd.img
tmp=$(mktemp -d)
printf 'default rths.conf\ntimeout 3\nconsole-mode keep\n' > "$tmp/loader.conf"
cat > "$tmp/rths.conf" <<EOT
title   RTHS target ($ver, Debian $kver PREEMPT_RT)
linux   /vmlinuz
initrd  /initrd.img
options root=UUID=$root_uuid ro quiet console=tty0 console=ttyS0,115200
EOT
cat > "$tmp/README.txt" <<EOT
RTHS target image $ver (docs/target-pc.md). Before the first boot you may put here:
  authorized_keys       SSH public keys for root (else a one-time root password is
                        printed on the console at first boot)
  rths-target.conf      the settings of rths-target (a copy of /etc/rths/rths-target.conf)
  50-rths-lab.network   the lab network (systemd-networkd; the default is DHCP)
EOT
mcopy -i "$esp" "$tmp/loader.conf" ::/loader/loader.conf
mcopy -i "$esp" "$tmp/rths.conf" ::/loader/entries/rths.conf
mcopy -i "$esp" "$tmp/README.txt" ::/rths/README.txt
cp deploy/rths-target.conf "$tmp/rths-target.conf.example"
mcopy -i "$esp" "$tmp/rths-target.conf.example" ::/rths/rths-target.conf.example
rm -rf "$tmp"

# ---- the root file system from the tree, then the disk ----
used=$(du -sm "$tree" | cut -f1)
root_mib=$(( used + used / 4 + 512 ))
rootimg=$out/root.img
rm -f "$rootimg"
mkfs.ext4 -q -L rths-root -U "$root_uuid" -d "$tree" "$rootimg" "${root_mib}M"
img=$out/rths-target-$ver.img
rm -f "$out"/rths-target-*.img
total=$(( 1 + esp_mib + root_mib + 1 ))
truncate -s "${total}M" "$img"
sfdisk -q "$img" <<EOT
label: gpt
start=1MiB, size=${esp_mib}MiB, type=C12A7328-F81F-11D2-BA4B-00A0C93EC93B, name="EFI system"
start=$((1 + esp_mib))MiB, type=4F68BCE3-E8CD-4DB1-96E7-FBCAF984B709, name="rths-root"
EOT
dd if="$esp" of="$img" bs=1M seek=1 conv=notrunc,sparse status=none
dd if="$rootimg" of="$img" bs=1M seek=$((1 + esp_mib)) conv=notrunc,sparse status=none
rm -f "$esp" "$rootimg"
echo "image: $img ($(du -m --apparent-size "$img" | cut -f1) MiB, $(du -m "$img" | cut -f1) MiB on disk) in $(( $(date +%s) - t0 )) s"
