#include "core/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

namespace mtq {
namespace {

// "<step> <file>[ to <to>]: <errno text>", called right after the failed
// call: errno is read first, as building the message allocates, and
// allocation may touch errno.
std::string Failed(const char* step, const std::string& file, const std::string& to = "") {
  const int err = errno;
  std::string what = std::string(step) + " " + file;
  if (!to.empty()) what += " to " + to;
  return what + ": " + std::strerror(err);
}

}  // namespace

bool WriteAll(int fd, std::string_view data) {
  while (!data.empty()) {
    const ssize_t w = ::write(fd, data.data(), data.size());
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data.remove_prefix(static_cast<size_t>(w));
  }
  return true;
}

std::string WriteFileAtomically(const std::string& path, const std::vector<std::string_view>& parts,
                                Durability durability) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  // 0666 less the umask, as fopen and ofstream create files.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) return Failed("create", tmp);
  std::string error;
  for (const auto& part : parts) {
    if (!WriteAll(fd, part)) {
      error = Failed("write", tmp);
      break;
    }
  }
  if (error.empty() && durability == Durability::kFsync && ::fsync(fd) != 0) {
    error = Failed("fsync", tmp);
  }
  if (::close(fd) != 0 && error.empty()) error = Failed("close", tmp);
  if (error.empty() && std::rename(tmp.c_str(), path.c_str()) != 0) {
    error = Failed("rename", tmp, path);
  }
  if (!error.empty()) {
    std::remove(tmp.c_str());
    return error;
  }
  if (durability == Durability::kFsync) {
    // The rename lives in the directory: sync it too. A failure here leaves
    // the new file in place, so it is not reported as a failed write.
    const auto parent = std::filesystem::path(path).parent_path();
    const int dfd =
        ::open(parent.empty() ? "." : parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      ::fsync(dfd);
      ::close(dfd);
    }
  }
  return "";
}

int RemoveAbandonedTempFiles(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  int removed = 0;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const size_t at = name.rfind(".tmp.");
    if (at == std::string::npos || at + 5 >= name.size()) continue;
    const std::string pid = name.substr(at + 5);
    if (pid.find_first_not_of("0123456789") != std::string::npos || pid.size() > 9) continue;
    const pid_t owner = static_cast<pid_t>(std::stol(pid));
    // kill(pid, 0) fails with ESRCH only when no such process exists.
    if (owner == ::getpid() || ::kill(owner, 0) == 0 || errno != ESRCH) continue;
    if (fs::remove(e.path(), ec)) ++removed;
  }
  return removed;
}

}  // namespace mtq
