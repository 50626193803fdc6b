// Test helper: runs a real binary as a child process and makes sure it is
// gone on every exit path (a failed assertion too).
#ifndef MTQ_TESTS_COMMON_SUBPROCESS_H_
#define MTQ_TESTS_COMMON_SUBPROCESS_H_

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace mtq::testing {

inline std::string BinDir() {
  const char* b = std::getenv("MTQ_BIN");
#ifdef MTQ_BIN_DIR
  return b ? b : MTQ_BIN_DIR;
#else
  return b ? b : "build/bin";
#endif
}

class Subprocess {
 public:
  // Starts argv[0] (a path) with stdout+stderr to `log_path`.
  Subprocess(const std::vector<std::string>& argv, const std::string& log_path) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
  }
  ~Subprocess() {
    if (running()) {
      Signal(SIGKILL);
      Wait(std::chrono::seconds(5));
    }
  }
  pid_t pid() const { return pid_; }
  bool running() {
    if (exited_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exited_ = true;
      status_ = status;
    }
    return !exited_;
  }
  void Signal(int sig) {
    if (!exited_) ::kill(pid_, sig);
  }
  // Exit code (or 128+signal), or nullopt on timeout.
  std::optional<int> Wait(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (running()) {
      if (std::chrono::steady_clock::now() > until) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (WIFEXITED(status_)) return WEXITSTATUS(status_);
    return 128 + WTERMSIG(status_);
  }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

// Runs a shell command, returns (exit code, stdout).
inline std::pair<int, std::string> RunCapture(const std::string& cmd) {
  std::string out;
  FILE* f = ::popen(cmd.c_str(), "r");
  if (f == nullptr) return {-1, ""};
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) out.append(buf.data(), n);
  const int status = ::pclose(f);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

// `v` in base 36 (0-9, a-z): short names for pids.
inline std::string Base36(uint64_t v) {
  const char* digits = "0123456789abcdefghijklmnopqrstuvwxyz";
  std::string s;
  do {
    s.insert(s.begin(), digits[v % 36]);
    v /= 36;
  } while (v != 0);
  return s;
}

// `n` random base-36 characters (std::random_device).
inline std::string RandomBase36(size_t n) {
  static std::mutex mu;
  static std::random_device device;
  std::lock_guard<std::mutex> lock(mu);
  std::string s;
  while (s.size() < n) s += Base36(device() % 36);
  return s;
}

// This test run's tag, the same for the whole process: its pid and 6 random
// characters, so that two runs at once never name a resource of the machine
// (a temp folder, a network, a session) alike, in two pid namespaces either,
// where the pids repeat.
inline const std::string& RunTag() {
  static const std::string tag = Base36(static_cast<uint64_t>(::getpid())) + "-" + RandomBase36(6);
  return tag;
}

// A fresh name per call: `prefix`, the run's tag and a count of this process.
inline std::string UniqueName(const std::string& prefix) {
  static std::atomic<int> count{0};
  return prefix + RunTag() + "-" + std::to_string(count++);
}

// A fresh name of `max_len` characters (interface names have at most 15):
// `prefix`, the pid in base 36, and random characters up to max_len (4 at
// least, past max_len where prefix and pid leave less room). What it names
// must still be made exclusively (mkdir, ip link add), so that the rare
// collision fails instead of sharing.
inline std::string ShortUniqueName(const std::string& prefix, size_t max_len) {
  const std::string pid = Base36(static_cast<uint64_t>(::getpid()));
  const size_t used = prefix.size() + pid.size();
  return prefix + pid + RandomBase36(used + 4 <= max_len ? max_len - used : 4);
}

// A domain id per test process so that concurrent tests never see each other.
// True while `pid` runs: a zombie has ended (a process another test started
// is reparented when its launcher exits, and the sandbox's init may reap it
// seconds later).
inline bool ProcessRunning(int64_t pid) {
  if (pid <= 0 || ::kill(static_cast<pid_t>(pid), 0) != 0) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const size_t paren = text.rfind(')');
  return paren == std::string::npos || text.compare(paren + 1, 3, " Z ") != 0;
}

// A DDS domain (100-219) no other test process holds, and of those the one
// least recently taken: held by an flock on /tmp/mtq-test-domain-<d>.lock
// until the process exits, and stamped (mtime) when taken. The same salt
// gives the same domain within a process. A plain hash of pid and salt let
// two concurrent cluster tests share a domain now and then (their actors
// wrote to both replay servers); and a domain reused soon after a test that
// kill -9'ed a process there can meet the dead process's shared-memory port,
// which its peers still map (so `fastdds shm clean` keeps it): a new process
// given that port stays deaf.
inline int UniqueDomain(int salt = 0) {
  static std::mutex mu;
  static std::map<int, int> by_salt;
  std::lock_guard<std::mutex> lock(mu);
  if (const auto it = by_salt.find(salt); it != by_salt.end()) return it->second;
  auto path = [](int d) { return "/tmp/mtq-test-domain-" + std::to_string(d) + ".lock"; };
  std::vector<std::pair<int64_t, int>> by_age;  // (last taken, ns; domain), never taken first
  for (int d = 100; d < 220; ++d) {
    struct stat st {};
    const int64_t t =
        ::stat(path(d).c_str(), &st) == 0
            ? static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec
            : 0;
    by_age.emplace_back(t, d);
  }
  std::sort(by_age.begin(), by_age.end());
  for (const auto& [age, d] : by_age) {
    const int fd = ::open(path(d).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {  // kept open: held until exit
      ::futimens(fd, nullptr);                  // taken now
      by_salt[salt] = d;
      return d;
    }
    ::close(fd);
  }
  return 100 + (::getpid() * 7 + salt) % 120;  // all taken: share one, as before
}

}  // namespace mtq::testing

#endif  // MTQ_TESTS_COMMON_SUBPROCESS_H_
