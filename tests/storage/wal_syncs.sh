#!/bin/sh
# A WAL flush reaches the disk: WalTest.AppendFlushRecover run under strace
# makes an fdatasync, and a test of the WAL's records that writes no file
# (the control, same binary) makes none,
# so the count is the WAL's own. A kill -9 cannot tell (the page cache keeps
# the bytes); only the system call shows that Flush asks the disk.
#   wal_syncs.sh STORAGE_TEST
set -eu
command -v strace >/dev/null || { echo "needs strace (launch/setup.sh --tests installs it)"; exit 77; }
bin=$1 log=$(mktemp /tmp/mtq-wal-syncs.XXXXXX)
trap 'rm -f "$log"' EXIT
syncs() {  # $1 = gtest filter: the fdatasync calls of that test's process
  strace -f -qq -e trace=fdatasync -o "$log" "$bin" --gtest_filter="$1" >/dev/null
  grep -c "fdatasync(" "$log" || true
}
control=$(syncs 'WalRecordTest.TransitionRoundTrip')
flushed=$(syncs 'WalTest.AppendFlushRecover')
echo "fdatasync calls: $flushed with a WAL flush, $control without (the control)"
[ "$control" -eq 0 ] || { echo "the control made $control fdatasync calls: the count is not the WAL's"; exit 1; }
[ "$flushed" -ge 1 ] || { echo "Wal::Flush made no fdatasync: a flushed record is not on the disk"; exit 1; }
