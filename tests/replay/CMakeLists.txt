# Unit tests of mtq_replay, one suite per part (replay_server/<part>.h).
mtq_add_test(replay_test
  SOURCES
    table_test.cc
    selector_test.cc
    rate_limiter_test.cc
    replay_store_test.cc
    persistence_test.cc
    fuzz_test.cc
    seq_ledger_test.cc
  LIBS mtq_replay
  TIMEOUT 60)
