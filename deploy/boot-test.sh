#!/usr/bin/env bash
# deploy/boot-test.sh IMAGE [TIMEOUT_S] -- boot the target image in qemu (make image-boot):
# UEFI (OVMF), a 3 GiB copy of the image, 2 CPUs, and a network card on qemu's user
# network with restrict=on (the guest is isolated: nothing it sends leaves qemu).
# The boot entry of the copy gets systemd.show_status=1 and
# systemd.journald.forward_to_console=1, so the serial console (OUT/console.log) shows
# the first boot, the reboot, the key and rths-target's start line. Passes when all of
# these appear in order. Uses KVM when it works, else TCG (slow: ~10 min).
set -euo pipefail
cd "$(dirname "$0")/.."
img=$1 timeout=${2:-1500}
out=build/image/boot
ovmf=/usr/share/ovmf/OVMF.fd
command -v qemu-system-x86_64 >/dev/null && [ -f $ovmf ] || {
  echo "boot-test: needs qemu-system-x86 and ovmf (apt-get install qemu-system-x86 ovmf)" >&2; exit 1; }
mkdir -p $out
rm -f $out/console.log
cp --sparse=always "$img" $out/disk.img
truncate -s 3G $out/disk.img
export MTOOLS_SKIP_CHECK=1
mtype -i $out/disk.img@@1M ::/loader/entries/rths.conf |
  sed 's/^options .*/& systemd.show_status=1 systemd.journald.forward_to_console=1/' > $out/entry.conf
mcopy -o -i $out/disk.img@@1M $out/entry.conf ::/loader/entries/rths.conf
if [ -n "${BOOT_TEST_TCG:-}" ] || [ ! -w /dev/kvm ]; then accel=(-machine q35,accel=tcg -cpu max); else accel=(-machine q35,accel=kvm -cpu host); fi
t0=$(date +%s)
timeout "$timeout" qemu-system-x86_64 "${accel[@]}" -smp 2 -m 2048 -display none \
  -netdev user,id=n0,restrict=on -device virtio-net-pci,netdev=n0 \
  -serial file:$out/console.log -bios $ovmf -drive file=$out/disk.img,format=raw,if=virtio \
  > $out/qemu.log 2>&1 &
qpid=$!
want=("rths-firstboot: root file system grown" "rths-firstboot: new SSH host keys" "one-time root password"
      "rths-firstboot: RT CPU 1 isolated" "reboot: Restarting system" "rths-target-keygen: new link key"
      "rths-target: 4096 Hz, io loopback")
ok=0
while kill -0 $qpid 2>/dev/null; do
  sleep 5
  text=$(sed 's/\x1b\[[0-9;=]*[a-zA-Z]//g' $out/console.log 2>/dev/null || true)
  pos=0 found=0
  for w in "${want[@]}"; do
    rest=${text:$pos}
    [[ "$rest" == *"$w"* ]] || break
    pre=${rest%%"$w"*}
    pos=$(( pos + ${#pre} + ${#w} ))
    found=$((found + 1))
  done
  if [ $found -eq ${#want[@]} ]; then ok=1; break; fi
  if grep -q "KVM internal error" $out/qemu.log 2>/dev/null; then
    kill $qpid 2>/dev/null || true; wait $qpid 2>/dev/null || true
    echo "boot-test: KVM cannot run OVMF here (nested virtualisation); retrying with TCG" >&2
    exec env BOOT_TEST_TCG=1 bash "$0" "$@"
  fi
done
kill $qpid 2>/dev/null || true
wait $qpid 2>/dev/null || true
el=$(( $(date +%s) - t0 ))
if [ $ok = 1 ]; then
  echo "boot-test: PASS in $el s: ${want[*]/#/[}" | sed 's/ \[/ | /g'
  sed 's/\x1b\[[0-9;=]*[a-zA-Z]//g' $out/console.log | grep -a -E "rths-(firstboot|target|target-keygen)(\[[0-9]+\])?:" | cut -c1-200
else
  echo "boot-test: FAIL after $el s: '${want[$found]}' not seen ($out/console.log)" >&2
  exit 1
fi
