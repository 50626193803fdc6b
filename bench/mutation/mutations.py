"""The mutations of bench/mutation/run.py: each one small deliberate breakage,
an exact text substitution (old -> new, old found exactly once) in one file,
with the build targets and the tests that should catch it.

Fields:
  name     short id (the table's first column)
  what     the breakage, in words
  file     path relative to the repository root
  old/new  the substitution (old must occur exactly once in file)
  build    CMake targets to rebuild before the tests (the test targets carry
           the binaries they start through add_dependencies; `programs` is
           added where the tests start other mtq-* binaries too)
  ctest    regex for `ctest -R` ("" for none)
  pytest   pytest arguments, relative to the root ([] for none)
  optional True: skipped (not an error) where file is absent at this commit
"""

MUTATIONS = [
    dict(
        name="governance-unauthenticated",
        what="governance.xml allows unauthenticated participants",
        file="launch/mtqlib/security.py",
        old="<allow_unauthenticated_participants>false</allow_unauthenticated_participants>",
        new="<allow_unauthenticated_participants>true</allow_unauthenticated_participants>",
        build=["security_test", "programs"],
        ctest=r"^SecurityTest\.",
        pytest=["tests/launcher/test_security.py"],
    ),
    dict(
        name="governance-no-encryption",
        what="mtq/ topics' data and metadata not protected (ENCRYPT/SIGN -> NONE)",
        file="launch/mtqlib/security.py",
        old='mtq=rule.format(expr="mtq/*", prot="true", meta="SIGN", data="ENCRYPT"),',
        new='mtq=rule.format(expr="mtq/*", prot="true", meta="NONE", data="NONE"),',
        build=["security_test", "programs"],
        ctest=r"^SecurityTest\.",
        pytest=["tests/launcher/test_security.py"],
    ),
    dict(
        name="foreign-run-accepted",
        what="OfRun accepts every run id",
        file="core/wire_codec.cc",
        old="if (h.run_id() == run_id) return true;",
        new="if (h.run_id() == run_id || true) return true;",
        build=["reply_filter_test", "fuzz_cluster_test", "programs"],
        ctest=r"^RunFilterTest\.|^FuzzClusterTest\.",
        pytest=[],
    ),
    dict(
        name="ledger-gaps-off-by-one",
        what="the seq ledger counts one gap less per hole",
        file="replay_server/seq_ledger.cc",
        old="  a->gaps += seq - a->next_seq;",
        new="  if (seq > a->next_seq) a->gaps += seq - a->next_seq - 1;",
        build=["replay_test"],
        ctest=r"^SeqLedgerTest\.|^PersistenceTest\.TheSeqLedger",
        pytest=[],
    ),
    dict(
        name="wal-no-fdatasync",
        what="the WAL's flush skips fdatasync (still counted as a flush)",
        file="storage/wal.cc",
        old='  if (::fdatasync(fd) != 0) throw IoError("fdatasync", path);',
        new="  // mutation: fdatasync skipped",
        build=["storage_test", "replay_test"],
        ctest=r"^WalTest\.|^PersistenceTest\.|^wal_flush_calls_fdatasync$",
        pytest=[],
    ),
    dict(
        name="checkpoint-oldest",
        what="LoadLatest tries the oldest checkpoint first",
        file="rl/checkpointer.cc",
        old=("std::optional<ckpt::Checkpoint> Checkpointer::LoadLatest(std::string* path) const {\n"
             "  for (const std::string& f : List()) {\n"),
        new=("std::optional<ckpt::Checkpoint> Checkpointer::LoadLatest(std::string* path) const {\n"
             "  std::vector<std::string> oldest_first = List();\n"
             "  std::reverse(oldest_first.begin(), oldest_first.end());\n"
             "  for (const std::string& f : oldest_first) {\n"),
        build=["checkpointer_test"],
        ctest=r"^CheckpointerTest\.",
        pytest=[],
    ),
    dict(
        name="rate-limiter-never-blocks",
        what="AwaitCanInsert is ready at once, whatever the ratio (cancel still seen)",
        file="replay_server/rate_limiter.cc",
        old=("RateLimiter::Wait RateLimiter::AwaitCanInsert(int64_t n, std::chrono::milliseconds timeout) {\n"
             "  std::unique_lock<std::mutex> lock(mu_);\n"
             "  const bool ok = cv_.wait_for(lock, timeout, [&] { return cancelled_ || CanInsertLocked(n); });\n"),
        new=("RateLimiter::Wait RateLimiter::AwaitCanInsert(int64_t n, std::chrono::milliseconds timeout) {\n"
             "  std::unique_lock<std::mutex> lock(mu_);\n"
             "  const bool ok = true;  // mutation: never blocks\n"
             "  (void)timeout;\n"
             "  (void)n;\n"),
        build=["replay_test", "resilience_test", "programs"],
        ctest=(r"^RateLimiterTest\.|^ResilienceTest\.(ActorStoppedWhileFlowControlHolds"
               r"|ActorKilledMidRunLosesNothing)"),
        pytest=[],
    ),
    dict(
        name="peg-success-doubled",
        what="peg-insert-side succeeds within 0.14 instead of 0.07",
        file="tasks/peg_insert_side.cc",
        old="*success = obj_to_target <= 0.07;",
        new="*success = obj_to_target <= 0.14;",
        build=["tasks_test"],
        ctest=r"^PegInsertSide\.",
        pytest=[],
    ),
    dict(
        name="layers-include-check-off",
        what="check_layers.cmake lets every include through",
        file="cmake/check_layers.cmake",
        old='list(FIND ALLOWED_${folder} "${top}" ok)',
        new="set(ok 0)  # mutation: the forbidden-include check disabled",
        build=["check_layers"],
        ctest=r"^layers_check",
        pytest=[],
    ),
    dict(
        name="resend-skipped",
        what="ResendRecent returns before resending the logged batches",
        file="acting/transition_publisher.cc",
        old="if ((first && !resend_recovered_) || recent_.empty()) return true;",
        new="if (first || !first || recent_.empty()) return true;",
        build=["acting_test"],
        ctest=r"^TransitionPublisher\.",
        pytest=[],
    ),
    dict(
        name="identity-check-off",
        what="WriterIdentity::WroteAs always true",
        file="core/dds_identity.cc",
        old="  if (!enabled_) return true;\n  std::array<uint8_t, 6> bits;",
        new="  if (!enabled_ || true) return true;\n  std::array<uint8_t, 6> bits;",
        build=["security_test", "programs"],
        ctest=r"^SecurityTest\.EachSampleIsBoundToItsWritersCertificate",
        pytest=[],
        optional=True,
    ),
]
