# shellcheck shell=bash
# Shared paths and helpers for the tools/vcan_guest scripts (sourced, not run).
#
#   VCAN_GUEST_CACHE   cache folder (default: <repo>/build/vcan-guest)

VG_TOOLS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VG_REPO="$(cd "$VG_TOOLS/../.." && pwd)"
VG_CACHE="${VCAN_GUEST_CACHE:-$VG_REPO/build/vcan-guest}"
VG_KERNEL_DIR="$VG_CACHE/kernel"      # vmlinuz, modules/*.ko, insmod.order, package
VG_INITRD="$VG_CACHE/initrd.gz"
VG_OUT="$VG_CACHE/out"                # the guest's writable share

vg_log() { printf 'vcan-guest: %s\n' "$*" >&2; }
vg_die() { printf 'vcan-guest: error: %s\n' "$*" >&2; exit 1; }

# Seconds since the epoch with milliseconds, for the timings printed.
vg_now() { date +%s.%N | cut -c1-14; }
vg_since() { awk -v a="$1" -v b="$(vg_now)" 'BEGIN { printf "%.1f", b - a }'; }

# The statically linked busybox that goes into the initramfs.
vg_busybox() {
  local bb="${VCAN_GUEST_BUSYBOX:-/bin/busybox}"
  [[ -x $bb ]] || vg_die "no $bb: apt-get install busybox-static"
  if ldd "$bb" >/dev/null 2>&1; then
    vg_die "$bb is dynamically linked (the 'busybox' package): apt-get install busybox-static"
  fi
  printf '%s\n' "$bb"
}
