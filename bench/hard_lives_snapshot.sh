#!/usr/bin/env bash
# The rows of a hard-life run into the repository, as they come: every life
# of RUN not yet in DEST is added (launch/mtq merge-lives: each life once),
# the hard-life file and the config beside them, and DEST's report made anew
# from DEST's files alone. Run it after each leg, then commit DEST.
#   bench/hard_lives_snapshot.sh RUN DEST CONFIG
#   bench/hard_lives_snapshot.sh runs/hard-strong docs/results/hard-lives-strong \
#       deploy/configs/hard_lives.pbtxt
set -euo pipefail
[ $# -eq 3 ] || { sed -n 2,8p "$0"; exit 2; }
run=$1 dest=$2 config=$3
here="$(cd "$(dirname "$0")/.." && pwd)"
[ -f "$run/hard_lives.jsonl" ] || { echo "$run/hard_lives.jsonl: no hard-life file (launch/mtq hard-lives makes it)" >&2; exit 1; }
mkdir -p "$dest"
"$here/launch/mtq" merge-lives "$dest" "$run"
cp "$run/hard_lives.jsonl" "$dest/hard_lives.jsonl"
cp "$config" "$dest/config.pbtxt"
"$here/launch/mtq" report "$dest" >/dev/null
echo "snapshot: $dest ($(wc -l < "$dest/results/lives.jsonl") rows); report in $dest/report"
