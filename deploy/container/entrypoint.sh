#!/bin/sh
# The image's entry point: `ROLE [flags...]`.
#   actor | replay | learner | discriminator   the process, on $MTQ_CONFIG with its run
#                 folder $MTQ_RUN_DIR and id $MTQ_ID (or, with MTQ_ID_FROM_HOSTNAME=1, the
#                 ordinal at the end of the host name: a StatefulSet's pod "mtq-actor-3" is 3)
#   host NAME     this container as host NAME of the layout: the launcher starts and
#                 supervises that host's processes (launch/mtq up --host NAME)
#   discovery     Fast DDS's discovery server $MTQ_ID on $MTQ_DISCOVERY_PORT (11811), all interfaces
#   status        the statuses of the run's processes (mtq-status --json; with security, as the probe identity)
#   probe ROLE    exit 0 if this pod's ROLE:$MTQ_ID reports a healthy state on mtq/status
#                 (ready, running, waiting, done): readiness and liveness probes
#   prior-export  asks the replay server to export the prior (mtq-control export_prior)
#   lives [flags] one shard of a single-life protocol (mtq-single-life --shard I/N): a
#                 Kubernetes Indexed Job's pod, I = $JOB_COMPLETION_INDEX, N = $MTQ_SHARDS, rows
#                 to the run folder on a shared volume; a retried pod resumes its shard
set -eu
role="${1:-status}"
[ $# -gt 0 ] && shift
config="${MTQ_CONFIG:-/etc/mtqwale/run.pbtxt}"
run_dir="${MTQ_RUN_DIR:-/var/lib/mtqwale/run}"
id="${MTQ_ID:-0}"
if [ "${MTQ_ID_FROM_HOSTNAME:-0}" = 1 ]; then id="${HOSTNAME##*-}"; fi
# Kubernetes Secrets (launch/mtq security secrets) mounted under
# $MTQ_SECRETS/*/ become the security folder the config's dds.security.dir
# names ($MTQ_SECURITY_DIR): a Secret's keys are flat file names
# (actor-3.key.pem), the folder has identities/actor-3/key.pem.
secrets="${MTQ_SECRETS:-/etc/mtqwale/secrets}"
if [ -d "$secrets" ]; then
  sec="${MTQ_SECURITY_DIR:-/tmp/mtq-security}"
  mkdir -p "$sec/identities"
  for f in "$secrets"/*/*; do
    base="${f##*/}"
    case "$base" in
      identity_ca.pem|permissions_ca.pem|governance.p7s|identity_crl.pem) ln -sfn "$f" "$sec/$base" ;;
      *.cert.pem|*.key.pem|*.permissions.p7s)
        who="${base%%.*}"
        mkdir -p "$sec/identities/$who"
        ln -sfn "$f" "$sec/identities/$who/${base#*.}" ;;
    esac
  done
fi
case "$role" in
  actor|replay|learner|discriminator)
    mkdir -p "$run_dir"
    exec "mtq-$role" --config "$config" --run-dir "$run_dir" --id "$id" "$@" ;;
  host)
    exec python3 /opt/mtqwale/launch/mtq up "$config" --host "${1:?host NAME}" --run-dir "$run_dir" ;;
  discovery)
    exec fastdds discovery -i "$id" -l 0.0.0.0 -p "${MTQ_DISCOVERY_PORT:-11811}" ;;
  status)
    exec mtq-status --config "$config" --run-dir /tmp/mtq-status --json --log-level error \
      --identity probe "$@" ;;
  probe)
    want="${1:?probe ROLE}"
    mtq-status --config "$config" --run-dir /tmp/mtq-probe --json --wait-ms 3000 --log-level error \
        --identity probe |
      tr '{' '\n' | grep "\"role\":\"$want\",\"id\":$id," |
      grep -Eq '"state":"(ready|running|waiting|done)"' ;;
  prior-export)
    exec mtq-control --config "$config" --run-dir /tmp/mtq-control --target replay \
      --command export_prior --args "${1:-data/prior.mtqd}" ;;
  lives)
    index="${JOB_COMPLETION_INDEX:?lives: JOB_COMPLETION_INDEX (an Indexed Job sets it)}"
    shards="${MTQ_SHARDS:?lives: MTQ_SHARDS (the Job completions)}"
    mkdir -p "$run_dir"
    exec mtq-single-life --config "$config" --run-dir "$run_dir" \
      --shard "$index/$shards" --id "$index" "$@" ;;
  *) echo "entrypoint: unknown role '$role'" >&2; exit 2 ;;
esac
