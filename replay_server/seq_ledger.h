// Which transition seqs the store took, per actor incarnation: a gap (seqs
// never received) is a loss, an eviction is not. Every actor incarnation
// numbers its transitions from its own first_seq (time-based, so above the
// earlier ones'); the ledger counts what it accepted, rejected and never
// saw between that and the newest seq, and survives restarts through the
// WAL (kIncarnation records, kSeqAccounts in every segment's preamble).
#ifndef MTQ_REPLAY_SERVER_SEQ_LEDGER_H_
#define MTQ_REPLAY_SERVER_SEQ_LEDGER_H_

#include <cstdint>

#include "core/json.h"
#include "storage/wal_record.h"

namespace mtq::replay {

class SeqLedger {
 public:
  struct Totals {
    uint64_t accepted = 0, rejected = 0, gaps = 0;
  };

  // True when (actor, first_seq) is an incarnation the ledger has not seen.
  bool IsNew(uint32_t actor, uint64_t first_seq) const;
  // An incarnation starts (from a kIncarnation record, or before its first row).
  void Start(const storage::IncarnationStart& start);
  // One row past the store's dedupe, accepted or rejected (invalid), of the
  // incarnation that started at first_seq. first_seq 0 (not known: an older
  // sender, or a WAL record being recovered) puts the row in the actor's
  // newest incarnation at or below seq, or starts one at seq (first contact
  // is no gap).
  void Record(uint32_t actor, uint64_t first_seq, uint64_t seq, bool accepted);
  // A segment preamble's accounts replace everything counted so far.
  void Restore(const storage::SeqAccounts& accounts) { accounts_ = accounts; }

  const storage::SeqAccounts& accounts() const { return accounts_; }
  Totals totals() const;
  // {"accepted", "rejected", "gaps", "incarnations": [{actor, first_seq,
  // next_seq, accepted, rejected, gaps}, ...], "incarnations_total",
  // "incarnations_omitted"}: the totals over every incarnation, the list
  // only the kListed newest (by first_seq), so that a sender minting new
  // incarnations cannot grow the status row past its 64 KiB.
  Json ToJson() const;
  static constexpr size_t kListed = 64;

 private:
  // The account of (actor, first_seq), opened at first_seq when new.
  storage::SeqAccount& AccountOf(uint32_t actor, uint64_t first_seq);

  storage::SeqAccounts accounts_;
};

}  // namespace mtq::replay

#endif  // MTQ_REPLAY_SERVER_SEQ_LEDGER_H_
