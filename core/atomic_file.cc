#include "core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace mtq {
namespace {

// "<what>: <errno text>", read right after the call that failed.
std::string Failed(const std::string& what) { return what + ": " + std::strerror(errno); }

// write(2) until done: it may write less than asked.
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

}  // namespace

std::string WriteFileAtomically(const std::string& path, const std::vector<std::string_view>& parts,
                                Durability durability) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Failed("create " + tmp);
  std::string error;
  for (const auto& part : parts) {
    if (!WriteAll(fd, part)) {
      error = Failed("write " + tmp);
      break;
    }
  }
  if (error.empty() && durability == Durability::kFsync && ::fsync(fd) != 0) {
    error = Failed("fsync " + tmp);
  }
  if (::close(fd) != 0 && error.empty()) error = Failed("close " + tmp);
  if (error.empty() && std::rename(tmp.c_str(), path.c_str()) != 0) {
    error = Failed("rename " + tmp + " to " + path);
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

}  // namespace mtq
