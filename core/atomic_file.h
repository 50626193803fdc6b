// Whole-file replacement that a kill cannot tear: checkpoints, prior
// datasets and the replay limiter's state all go through it.
#ifndef MTQ_CORE_ATOMIC_FILE_H_
#define MTQ_CORE_ATOMIC_FILE_H_

#include <string>
#include <string_view>
#include <vector>

namespace mtq {

enum class Durability {
  kFsync,     // the data and the rename survive a power cut (fsync file, then dir)
  kKillSafe,  // only a process kill: no fsync, for state rewritten every second
};

// Writes the concatenation of `parts` to `path` through a temp file beside it
// (`path`.tmp.<pid>, which no reader of `path` lists) and a rename, so a
// reader, or a restart after a kill at any moment, sees the old file whole or
// the new one whole. One writer per path per process (the temp name is per
// process). Returns "" on success, else what failed, naming the file and
// errno ("write /run/x.tmp.12: No space left on device"); the temp file is
// then removed and `path` is untouched.
std::string WriteFileAtomically(const std::string& path, const std::vector<std::string_view>& parts,
                                Durability durability = Durability::kFsync);

// write(2) until all of `data` is written (it may write less than asked),
// retrying on EINTR; false on an error, with errno set.
bool WriteAll(int fd, std::string_view data);

// Removes the temp files a killed writer left in `dir` (`*.tmp.<pid>` whose
// process is gone; a live process's are in use). Owners of a folder call it
// at start. Returns how many it removed.
int RemoveAbandonedTempFiles(const std::string& dir);

}  // namespace mtq

#endif  // MTQ_CORE_ATOMIC_FILE_H_
