// Learner checkpoints on disk: <dir>/ckpt-<update_step>.bin, each a small
// header (magic, payload length, CRC-32) and a serialised mtq.ckpt.Checkpoint.
// Written to a temp file, fsynced and renamed, so a kill at any moment leaves
// either the old or the new file; a truncated or corrupt file is detected by
// the CRC and skipped in favour of the previous one. Keeps the newest `keep`.
#ifndef MTQ_RL_CHECKPOINTER_H_
#define MTQ_RL_CHECKPOINTER_H_

#include <optional>
#include <string>
#include <vector>

#include "idl/checkpoint.pb.h"

namespace mtq::rl {

class Checkpointer {
 public:
  Checkpointer(std::string dir, int keep);
  // Returns the path written. Throws std::runtime_error on I/O errors.
  std::string Save(const ckpt::Checkpoint& c);
  // The newest checkpoint that verifies, or nullopt when there is none.
  std::optional<ckpt::Checkpoint> LoadLatest(std::string* path = nullptr) const;
  // All checkpoint files, newest first.
  std::vector<std::string> List() const;
  // Reads and verifies one file; throws std::runtime_error naming the problem.
  static ckpt::Checkpoint Read(const std::string& path);

 private:
  std::string dir_;
  int keep_;
};

}  // namespace mtq::rl

#endif  // MTQ_RL_CHECKPOINTER_H_
