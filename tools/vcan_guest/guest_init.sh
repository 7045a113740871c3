#!/bin/busybox sh
# /init (PID 1) of the vcan guest, baked into the cached initramfs.
#
# Deliberately tiny: it only loads what is needed to reach the per-run control
# share and then execs /ctl/stage2.sh, which the host writes fresh for every
# run. So changing the run logic never requires rebuilding the initramfs.
/bin/busybox --install -s          # applet symlinks; also gives the kernel /sbin/modprobe
export PATH=/sbin:/bin:/usr/sbin:/usr/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev

die() {
    # No control share -> the host cannot get a message file; the console log
    # (ttyS0 -> file on the host) is the only channel. The host reports it.
    echo "vcan_guest-init: FATAL: $*" >/dev/console
    poweroff -f
    sleep 3600
}

for m in virtio_pci 9pnet_virtio 9p; do
    modprobe "$m" || die "modprobe $m failed"
done
mkdir -p /ctl
mount -t 9p -o trans=virtio,version=9p2000.L,cache=none ctl /ctl \
    || die "cannot mount the 9p control share"
[ -r /ctl/stage2.sh ] || die "no /ctl/stage2.sh on the control share"
exec /bin/sh /ctl/stage2.sh
