# Stage 2 of the vcan guest's PID 1, run by busybox sh from the initramfs.
# The host copies this file onto the 9p control share (/ctl) for every run,
# next to params.sh (sh-quoted settings) and cmd.sh (the command to run).
#
# Protocol with the host (tools/vcan_guest/harness/control.py and runner.py):
#   /ctl/error  one-line reason if the guest-side setup failed
#   /ctl/rc     the command's exit status, written only after it finished
# then `poweroff -f`, which makes QEMU exit.
set -u
CTL=/ctl

finish() {
    sync                      # flush writes (also mmap'd pages) on the cwd share
    poweroff -f
    sleep 3600                # PID 1 must never exit (kernel panic)
}
fail() {
    echo "$*" >"$CTL/error"
    echo "vcan_guest-stage2: FATAL: $*" >/dev/console
    finish
}
log() {
    [ "${VG_VERBOSE:-0}" = 1 ] || return 0
    read -r up _ </proc/uptime
    echo "vcan_guest-stage2: [$up] $*" >/dev/console
}

. "$CTL/params.sh" || fail "cannot read params.sh"

for m in virtio_console overlay; do
    modprobe "$m" || fail "modprobe $m failed"
done
modprobe virtio_rng 2>/dev/null   # only entropy; not fatal

# --- filesystem: host root read-only + tmpfs overlay, cwd read-write -------
log "modules loaded"
mkdir -p /lower /rw /newroot
# cache=loose: the root share is read-only for us, so aggressive caching of
# dentries/pages is safe and makes python imports etc. much faster.
mount -t 9p -o "trans=virtio,version=9p2000.L,ro,cache=loose,msize=$VG_MSIZE" hostroot /lower \
    || fail "cannot mount the host root over 9p"
mount -t tmpfs -o mode=0755 tmpfs /rw || fail "cannot mount tmpfs for the overlay"
mkdir -p /rw/upper /rw/work
mount -t overlay -o lowerdir=/lower,upperdir=/rw/upper,workdir=/rw/work overlay /newroot \
    || fail "cannot mount the overlay over the host root"

log "overlay mounted"
R=/newroot
mkdir -p "$R/proc" "$R/sys" "$R/dev" "$R/tmp"
mount -t proc proc "$R/proc" || fail "mount proc"
mount -t sysfs sysfs "$R/sys" || fail "mount sysfs"
mount -t devtmpfs devtmpfs "$R/dev" || fail "mount devtmpfs"
mkdir -p "$R/dev/pts" "$R/dev/shm"
mount -t devpts -o gid=5,mode=620,ptmxmode=666 devpts "$R/dev/pts" 2>/dev/null
# DDS (ROS 2) and python multiprocessing need a real, writable /dev/shm.
mount -t tmpfs -o mode=1777,nosuid,nodev shm "$R/dev/shm" || fail "mount /dev/shm"
[ -e "$R/dev/fd" ] || ln -s /proc/self/fd "$R/dev/fd"
chmod 1777 "$R/tmp"

# The caller's working directory, read-write, so results persist on the host.
# Mounted last so nothing above can shadow it (cwd may be under /tmp, /dev/shm).
# cache=mmap: no stale data caching, but shared writable mmap works (sqlite...).
mkdir -p "$R$VG_CWD" 2>/dev/null
mount -t 9p -o "trans=virtio,version=9p2000.L,cache=mmap,msize=$VG_MSIZE" cwd "$R$VG_CWD" \
    || fail "cannot mount the working directory $VG_CWD over 9p (read-write)"

log "mounts done"
# --- network: lo + vcan ------------------------------------------------------
hostname "$VG_HOSTNAME" 2>/dev/null
ip link set lo up || fail "cannot bring lo up"
for m in can can_raw can_bcm can_dev vcan; do
    modprobe "$m" || fail "modprobe $m failed"
done
# The control share inside the chroot too (cmd.sh, ip.batch, clockref).
mkdir -p "$R/run/vcan_guest"
mount -o bind "$CTL" "$R/run/vcan_guest" || fail "cannot bind-mount the control share"

# Clock: the kernel sets the time from the RTC in whole seconds, so the guest
# is up to 1 s off the host, whose clock stamps every file on the 9p shares
# (tests comparing mtimes with time.time() would see files from the future).
# The host stamps clockref when we create it; bracket that with the guest
# clock and step the guest clock by the difference (~30 ms accuracy).
chroot "$R" /bin/sh -c '
    f=/run/vcan_guest/clockref
    a=$(date +%s.%N); : >"$f"; b=$(date +%s.%N)
    r=$(stat -c %.9Y "$f") || exit 1
    off=$(awk -v r="$r" -v a="$a" -v b="$b" "BEGIN { printf \"%+.6f\", r - (a + b) / 2 }")
    echo "clock offset $off s" >/run/vcan_guest/clock.log
    date -s "$off seconds" >/dev/null' </dev/null >/dev/null 2>&1 || log "clock sync failed (not fatal)"

log "clock synced"
# busybox ip cannot create a vcan link: use the host's iproute2 inside the
# chroot, one `ip -batch` for all links (each exec over 9p costs time in TCG).
: >"$CTL/ip.batch"
for ifc in $VG_IFACES; do
    printf 'link add dev %s type vcan\nlink set dev %s txqueuelen %s up\n' \
        "$ifc" "$ifc" "$VG_TXQUEUELEN" >>"$CTL/ip.batch"
done
chroot "$R" "$VG_IP" -batch /run/vcan_guest/ip.batch >/dev/console 2>&1 \
    || fail "creating the vcan interfaces ($VG_IFACES) with $VG_IP failed"

log "vcan up"
# --- output ports: find the virtio-serial ports by name, not by number -------
OUT= ; ERR=
for d in /sys/class/virtio-ports/*; do
    [ -r "$d/name" ] || continue
    case "$(cat "$d/name")" in
        azimut.stdout) OUT=/dev/${d##*/} ;;
        azimut.stderr) ERR=/dev/${d##*/} ;;
    esac
done
[ -n "$OUT" ] && [ -c "$OUT" ] || fail "virtio-serial port azimut.stdout not found"
[ -n "$ERR" ] && [ -c "$ERR" ] || fail "virtio-serial port azimut.stderr not found"

# --- run ---------------------------------------------------------------------
log "running command"
echo started >"$CTL/started"
# The host's /bin/sh runs cmd.sh: cd to the cwd, then `env -i` with the
# caller's environment and exec of the command. stdin is /dev/null.
chroot "$R" /bin/sh /run/vcan_guest/cmd.sh </dev/null >"$OUT" 2>"$ERR"
rc=$?
echo "$rc" >"$CTL/rc.tmp" && mv "$CTL/rc.tmp" "$CTL/rc"
# End-of-output handshake (see Pump in harness/pump.py): writes to the ports may
# still be in flight inside QEMU; wait (bounded, 5 s) until the host saw the
# marker on both streams before powering off.
printf '\000vcan-guest-eof-%s\000' "$VG_EOF_TOKEN" >"$OUT"
printf '\000vcan-guest-eof-%s\000' "$VG_EOF_TOKEN" >"$ERR"
i=0
while [ $i -lt 250 ] && ! { [ -e "$CTL/eof.stdout" ] && [ -e "$CTL/eof.stderr" ]; }; do
    usleep 20000
    i=$((i + 1))
done
finish
