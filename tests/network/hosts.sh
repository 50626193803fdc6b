#!/usr/bin/env bash
# Test hosts on this machine: each a network namespace joined to one bridge
# by a veth pair, with its own mount namespace (its own /dev/shm, so nothing
# crosses hosts through shared memory) and its own host name. A host is held
# by a sleeping process whose namespaces `exec` enters (nsenter). Needs root.
#
#   hosts.sh up NAME N          hosts NAME-a, NAME-b, ... at 10.231.S.1, .2, ...
#                               (S a /24 no other set of hosts or interface of
#                               this machine has, probed from NAME's hash on,
#                               or from SUBNET_FROM), a bridge NAME-br; exit 3,
#                               nothing made, when NAME's hosts exist already
#   hosts.sh exec NAME H CMD... CMD on host H (a, b, ...), in its namespaces
#   hosts.sh ip NAME H          the host's address
#   hosts.sh link NAME H up|down    its link to the bridge
#   hosts.sh multicast NAME off|on  multicast between the hosts
#   hosts.sh sshd NAME KEYS     an sshd on every host (root, key KEYS/id only)
#   hosts.sh down NAME          stop every process of the hosts, remove them
#
# PRIVATE=DIR hosts.sh up ...: each host gets its own empty DIR (a tmpfs),
# as machines have their own disks (the run folder of `up --ssh` has the same
# path everywhere).
set -euo pipefail
cmd="$1"; name="$2"
root=/run/mtq-test-hosts
state="$root/$name"
subnet() { cat "$state/subnet"; }
# The third byte of a 10.231.S.0/24 that no other set of hosts holds (its
# state names it) and no interface or route of any network namespace of this
# machine uses, from NAME's hash (or SUBNET_FROM) on; chosen and recorded
# under a lock, so two sets made at once never share one. Freed by `down`.
pick_subnet() {
  exec 9>"$root/.subnets.lock"
  flock 9
  local used start s k
  used=$( { cat "$root"/*/subnet 2>/dev/null || true
            { ip -4 -o addr show; ip -4 route show
              ip -all netns exec sh -c 'ip -4 -o addr show; ip -4 route show'; } 2>/dev/null |
              grep -o '10\.231\.[0-9]*\.' | cut -d. -f3 || true; } | sort -un)
  start=${SUBNET_FROM:-$(( $(printf '%s' "$name" | cksum | cut -d' ' -f1) % 200 + 20 ))}
  for k in $(seq 0 199); do
    s=$(( (start - 20 + k) % 200 + 20 ))
    if ! printf '%s\n' $used | grep -qx "$s"; then
      echo "$s" > "$state/subnet"
      exec 9>&-
      return 0
    fi
  done
  exec 9>&-
  echo "hosts.sh: no free subnet in 10.231.20-219.0/24" >&2
  return 1
}
holder() { cat "$state/$1.pid"; }
ns() { echo "${name}-$1"; }

case "$cmd" in
  up)
    n="$3"; mkdir -p "$root"
    # The name is this set's alone: another set of that name (a second run
    # that drew it too) is left as it is.
    if ! mkdir "$state" 2>/dev/null; then
      echo "hosts.sh: hosts $name exist already ($state)" >&2
      exit 3
    fi
    # A failure below takes down what was made so far (the name is ours).
    trap '"$0" down "$name" >/dev/null 2>&1 || true' EXIT
    pick_subnet; s=$(subnet)
    ip link add "${name}-br" type bridge
    ip link set "${name}-br" up
    i=0
    for h in $(echo a b c d e f | cut -d' ' -f1-"$n"); do
      i=$((i + 1))
      ip netns add "$(ns "$h")"
      ip link add "${name}-$h" type veth peer name eth0 netns "$(ns "$h")"
      ip link set "${name}-$h" master "${name}-br" up
      ip -n "$(ns "$h")" link set lo up
      ip -n "$(ns "$h")" addr add "10.231.$s.$i/24" dev eth0
      ip -n "$(ns "$h")" link set eth0 up
      ip -n "$(ns "$h")" route add 224.0.0.0/4 dev eth0
      echo "10.231.$s.$i" > "$state/$h.ip"
      # The holder: a private mount namespace with an empty /dev/shm and
      # the host's name, alive until `down`.
      ip netns exec "$(ns "$h")" unshare --mount --uts --propagation private \
        sh -c "mount -t tmpfs -o mode=1777 tmpfs /dev/shm && hostname ${name}-$h &&
               { [ -z '${PRIVATE:-}' ] || { mkdir -p '${PRIVATE:-}' && mount -t tmpfs tmpfs '${PRIVATE:-}'; }; } &&
               exec sleep infinity" \
        </dev/null >/dev/null 2>&1 &
      echo $! > "$state/$h.pid"
    done
    for h in $(echo a b c d e f | cut -d' ' -f1-"$n"); do  # until each holder has its /dev/shm
      for _ in $(seq 100); do
        [ "$(nsenter -t "$(holder "$h")" -u hostname 2>/dev/null)" = "${name}-$h" ] && break
        sleep 0.05
      done
    done
    trap - EXIT
    ;;
  exec)
    h="$3"; shift 3
    exec nsenter -t "$(holder "$h")" -n -m -u -- "$@"
    ;;
  ip) cat "$state/$3.ip" ;;
  sshd)
    keys="$3"; mkdir -p "$keys" /run/sshd
    [ -e "$keys/host_key" ] || ssh-keygen -q -t ed25519 -N '' -f "$keys/host_key"
    [ -e "$keys/id" ] || ssh-keygen -q -t ed25519 -N '' -f "$keys/id"
    cp "$keys/id.pub" "$keys/authorized_keys"
    for f in "$state"/*.pid; do
      h=$(basename "$f" .pid)
      nsenter -t "$(holder "$h")" -n -m -u -- /usr/sbin/sshd -f /dev/null -h "$keys/host_key" \
        -o ListenAddress="$(cat "$state/$h.ip")" -o AuthorizedKeysFile="$keys/authorized_keys" \
        -o StrictModes=no -o PermitRootLogin=prohibit-password -o PasswordAuthentication=no \
        -o KbdInteractiveAuthentication=no -o UsePAM=no -o PidFile="$state/$h.sshd"
    done
    ;;
  link) ip link set "${name}-$3" "$4" ;;
  multicast)
    # Off: the bridge floods no multicast to its ports, and no host has a
    # route for it (a send to 239.255.0.1 fails). The interface's MULTICAST
    # flag alone stops neither.
    flood=$([ "$3" = off ] && echo off || echo on)
    for f in "$state"/*.pid; do
      h=$(basename "$f" .pid)
      bridge link set dev "${name}-$h" mcast_flood "$flood"
      if [ "$3" = off ]; then
        ip -n "$(ns "$h")" route del 224.0.0.0/4 dev eth0 2>/dev/null || true
      else
        ip -n "$(ns "$h")" route replace 224.0.0.0/4 dev eth0
      fi
    done
    ;;
  down)
    for f in "$state"/*.pid; do
      [ -e "$f" ] || continue
      h=$(basename "$f" .pid)
      # Every process in the host's network namespace, then the holder.
      for p in $(ip netns pids "$(ns "$h")" 2>/dev/null); do kill -9 "$p" 2>/dev/null || true; done
      ip netns del "$(ns "$h")" 2>/dev/null || true
    done
    ip link del "${name}-br" 2>/dev/null || true
    rm -rf "$state"
    ;;
  *) echo "hosts.sh: unknown command $cmd" >&2; exit 2 ;;
esac
