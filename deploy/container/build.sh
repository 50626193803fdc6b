#!/usr/bin/env bash
# Builds the mtqwale image (deploy/container/Containerfile) from this
# checkout's build (launch/setup.sh first): podman, or docker.
#
#   deploy/container/build.sh [--if-engine] [TAG=mtqwale:latest]
#
# --if-engine: exit 77 (a skip, for ctest) where neither podman nor docker is.
# The base is debian:bookworm: taken from the local store, else pulled, else
# (no registry reachable, as on a machine with only Debian's archive) made
# here with debootstrap --variant=minbase and imported; the script says which.
# On this kind of machine podman runs with runc and cgroupfs and without
# default ulimits: containers.conf of deploy/container (CONTAINERS_CONF).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
IF_ENGINE=0
if [ "${1:-}" = --if-engine ]; then IF_ENGINE=1; shift; fi
TAG="${1:-mtqwale:latest}"
MIRROR="${MTQ_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
export CONTAINERS_CONF="${CONTAINERS_CONF:-$ROOT/deploy/container/containers.conf}"
ENGINE="${MTQ_CONTAINER_ENGINE:-$(command -v podman || command -v docker || true)}"
if [ -z "$ENGINE" ]; then
  [ "$IF_ENGINE" = 1 ] && { echo "build.sh: no podman or docker: skipped"; exit 77; }
  echo "build.sh: error: neither podman nor docker is installed" >&2; exit 1
fi
[ -x "$ROOT/build/bin/mtq-actor" ] || { echo "build.sh: error: no build; run launch/setup.sh" >&2; exit 1; }

if "$ENGINE" image exists debian:bookworm 2>/dev/null || "$ENGINE" image inspect debian:bookworm >/dev/null 2>&1; then
  echo "build.sh: base debian:bookworm from the local store"
elif "$ENGINE" pull -q docker.io/library/debian:bookworm >/dev/null 2>&1; then
  "$ENGINE" tag docker.io/library/debian:bookworm debian:bookworm
  echo "build.sh: base debian:bookworm pulled from docker.io"
else
  command -v debootstrap >/dev/null || { echo "build.sh: error: no registry and no debootstrap" >&2; exit 1; }
  echo "build.sh: no registry reachable: making debian:bookworm with debootstrap ($MIRROR)"
  base="$(mktemp -d /tmp/mtq-bookworm.XXXXXX)"
  debootstrap --variant=minbase bookworm "$base" "$MIRROR" >"$base.log" 2>&1 ||
    { echo "build.sh: error: debootstrap failed, see $base.log" >&2; exit 1; }
  printf 'Types: deb\nURIs: %s\nSuites: bookworm bookworm-updates\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
    "$MIRROR" > "$base/etc/apt/sources.list.d/debian.sources"
  rm -f "$base/etc/apt/sources.list"
  tar -C "$base" -c . | "$ENGINE" import - debian:bookworm >/dev/null
  rm -rf "$base" "$base.log"
fi

# The image's files: the runtime binaries and what they read under MTQ_ROOT.
stage="$ROOT/build/container-stage"
rm -rf "$stage" && mkdir -p "$stage/build/bin" "$stage/deploy" "$stage/tasks"
cp "$ROOT"/build/bin/mtq-* "$stage/build/bin/"
cp -r "$ROOT/deploy/dds_profiles.xml" "$ROOT/deploy/configs" "$ROOT/deploy/prior" \
      "$ROOT/deploy/container" "$stage/deploy/"
cp -r "$ROOT/tasks/assets" "$stage/tasks/"
cp -r "$ROOT/launch" "$stage/" && rm -rf "$stage/launch/mtqlib/__pycache__"
start=$(date +%s)
"$ENGINE" build -q -f "$ROOT/deploy/container/Containerfile" -t "$TAG" "$stage" >/dev/null
echo "build.sh: built $TAG in $(( $(date +%s) - start )) s ($("$ENGINE" image inspect "$TAG" --format '{{.Size}}' | awk '{printf "%.0f MB", $1/1e6}'))"
