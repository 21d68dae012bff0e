#!/usr/bin/env bash
# The README's first command on a machine that has nothing: a minimal Debian 12 (debootstrap --variant=minbase)
# in DIR, the committed tree (git archive HEAD) copied in, and `scripts/demo` run inside it as root, package
# installation included. Prints how long each step took. Needs root, debootstrap and Debian's mirror.
#   tools/fresh_machine_demo.sh DIR [MIRROR]   (DIR must not exist; remove it afterwards)
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: tools/fresh_machine_demo.sh DIR [MIRROR]" >&2; exit 2; }
root=$1
mirror=${2:-http://deb.debian.org/debian}
[ ! -e "$root" ] || { echo "fresh_machine_demo: $root exists" >&2; exit 2; }
cd "$(dirname "$0")/.."

start=$(date +%s)
debootstrap --variant=minbase bookworm "$root" "$mirror" > "$root.debootstrap.log" 2>&1 ||
  { echo "fresh_machine_demo: debootstrap failed, see $root.debootstrap.log" >&2; exit 1; }
echo "deb $mirror bookworm main" > "$root/etc/apt/sources.list"
based=$(date +%s)
echo "fresh_machine_demo: minimal Debian 12 in $((based - start)) s" >&2

mkdir -p "$root/root/maskslam"
git archive HEAD | tar -x -C "$root/root/maskslam"
mount -t proc proc "$root/proc"
trap 'umount "$root/proc"' EXIT
cp /etc/resolv.conf "$root/etc/resolv.conf"
demo_start=$(date +%s)
chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/sbin:/usr/bin:/sbin:/bin bash -c 'cd /root/maskslam && scripts/demo'
demo_end=$(date +%s)
echo "fresh_machine_demo: scripts/demo on it, packages included, in $((demo_end - demo_start)) s" >&2
