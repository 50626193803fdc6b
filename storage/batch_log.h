// BatchLog: the actor's durable copy of the transition batches it hands to
// DDS. A batch that write() accepted sits in the writer's history until the
// replay server acknowledges it; under flow control that is up to a full
// history (64 batches), and a kill -9 loses it. Logged before the write, the
// batches come back at the next start and are resent; the replay server keeps
// only what it lacks, by (actor id, transition seq).
//
// Files: Wal segments under <run_dir>/actor_log/actor-<id>/, one
// record per batch (the CDR bytes of the wire sample). Every record reaches
// the kernel inside Append (so it survives the process's kill -9) and is
// fdatasync'ed within the flush interval (a machine crash); an Append that
// meets the flusher's fdatasync waits for it. Segments older than the newest
// `keep` batches are deleted, so the disk use is bounded.
#ifndef MTQ_STORAGE_BATCH_LOG_H_
#define MTQ_STORAGE_BATCH_LOG_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/dds.h"
#include "storage/wal.h"

namespace mtq::storage {

class BatchLog {
 public:
  BatchLog(const std::string& dir, size_t keep);
  BatchLog(const BatchLog&) = delete;
  BatchLog& operator=(const BatchLog&) = delete;

  // The newest `keep` batches of earlier runs of this actor, oldest first.
  // Call once, before the first Append.
  std::vector<wire::TransitionBatch> Recover();
  // Batches over the WAL's record limit, and any on an I/O error, are not
  // logged (warned once each); the actor goes on.
  void Append(const wire::TransitionBatch& w);

  const std::string& dir() const { return wal_.dir(); }

 private:
  Wal wal_;
  const size_t keep_;
  uint64_t next_ordinal_ = 0;  // records logged so far, recovered ones included
  uint64_t too_large_ = 0;
  uint64_t write_errors_ = 0;
};

}  // namespace mtq::storage

#endif  // MTQ_STORAGE_BATCH_LOG_H_
