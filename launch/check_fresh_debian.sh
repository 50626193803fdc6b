#!/usr/bin/env bash
# Runs the README's commands in a minimal Debian 12 root made from nothing
# (debootstrap --variant=minbase: the base system only, no compiler, CMake,
# git or OpenGL headers), the way a new user on a bare machine or a
# debian:bookworm container would. Catches packages that setup.sh forgets
# because this development image happens to ship them.
#
#   launch/check_fresh_debian.sh [--root DIR] [--reuse] [--commit REV] [test|demo|both]
#
#   --root DIR  where the root is made (default /tmp/mtq-fresh-debian); it is
#               deleted first unless --reuse is given
#   --reuse     keep an existing root's base system (saves the debootstrap,
#               about 2 minutes); the project copy inside is always new
#   --commit REV  check the tree of commit REV (git archive) instead of the
#               working tree
#   test|demo|both  which README command(s) to run (default test)
#
# Needs root (debootstrap, chroot, mounts) and Debian's package archive.
# The copy of the project is the working tree's tracked and untracked,
# not-ignored files: uncommitted changes are checked too.
set -euo pipefail
cd "$(dirname "$0")/.."

ROOT_DIR=/tmp/mtq-fresh-debian
REUSE=0
COMMIT=""
WHAT=test
MIRROR=${MTQ_DEBIAN_MIRROR:-http://deb.debian.org/debian}
while [ $# -gt 0 ]; do
  case "$1" in
    --root) ROOT_DIR=$2; shift 2 ;;
    --reuse) REUSE=1; shift ;;
    --commit) COMMIT=$2; shift 2 ;;
    test|demo|both) WHAT=$1; shift ;;
    -h|--help) sed -n '2,21p' "$0"; exit 0 ;;
    *) echo "check_fresh_debian: unknown argument: $1" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" -eq 0 ] || { echo "check_fresh_debian: error: needs root" >&2; exit 1; }
command -v debootstrap >/dev/null || {
  echo "check_fresh_debian: error: debootstrap missing (apt-get install debootstrap)" >&2; exit 1; }

unmount_all() {
  for m in dev/shm dev/pts dev proc sys; do
    mountpoint -q "$ROOT_DIR/$m" 2>/dev/null && umount -l "$ROOT_DIR/$m" || true
  done
}
trap unmount_all EXIT

start=$(date +%s)
if [ "$REUSE" -eq 0 ] || [ ! -x "$ROOT_DIR/bin/bash" ]; then
  unmount_all
  rm -rf "$ROOT_DIR"
  echo "check_fresh_debian: debootstrap --variant=minbase bookworm $ROOT_DIR"
  debootstrap --variant=minbase bookworm "$ROOT_DIR" "$MIRROR" > /tmp/mtq-debootstrap.log 2>&1 || {
    echo "check_fresh_debian: error: debootstrap failed, see /tmp/mtq-debootstrap.log" >&2; exit 1; }
fi
base_done=$(date +%s)

# The project, as a clone would see it (no build/, no runs/).
rm -rf "$ROOT_DIR/src"
mkdir -p "$ROOT_DIR/src"
if [ -n "$COMMIT" ]; then
  git archive "$COMMIT" | tar -xf - -C "$ROOT_DIR/src"
else
  git ls-files -z --cached --others --exclude-standard |
    tar --null -T - -cf - | tar -xf - -C "$ROOT_DIR/src"
fi

mount -t proc proc "$ROOT_DIR/proc"
mount -t sysfs sys "$ROOT_DIR/sys"
mount --bind /dev "$ROOT_DIR/dev"
mount -t devpts devpts "$ROOT_DIR/dev/pts"
mount -t tmpfs -o size=2g shm "$ROOT_DIR/dev/shm"   # Fast DDS's shared-memory transport
cp /etc/resolv.conf "$ROOT_DIR/etc/resolv.conf"

case "$WHAT" in
  test) cmds=("./launch/setup.sh && ./launch/mtq test") ;;
  demo) cmds=("./launch/setup.sh && ./launch/mtq demo") ;;
  both) cmds=("./launch/setup.sh && ./launch/mtq test" "./launch/setup.sh && ./launch/mtq demo") ;;
esac
rc=0
for c in "${cmds[@]}"; do
  echo "check_fresh_debian: [chroot] $c"
  chroot "$ROOT_DIR" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    LANG=C.UTF-8 /bin/bash -c "cd /src && $c" || { rc=$?; break; }
done
end=$(date +%s)
echo "check_fresh_debian: base system $((base_done - start)) s, setup + commands $((end - base_done)) s, rc $rc"
exit $rc
