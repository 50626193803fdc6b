// One metrics file per process: <run_dir>/metrics/<role>-<id>.jsonl, one JSON
// object per line, flushed per line so a killed process loses at most one row
// and plots can be drawn while the run goes on.
#ifndef MTQ_CORE_METRICS_H_
#define MTQ_CORE_METRICS_H_

#include <cstdio>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>

namespace mtq {

class MetricsFile {
 public:
  MetricsFile(const std::string& run_dir, const std::string& role, uint32_t id) {
    const auto dir = std::filesystem::path(run_dir) / "metrics";
    std::filesystem::create_directories(dir);
    path_ = (dir / (role + "-" + std::to_string(id) + ".jsonl")).string();
    file_ = std::fopen(path_.c_str(), "a");
    if (file_ == nullptr) throw std::runtime_error("cannot open metrics file " + path_);
  }
  ~MetricsFile() { std::fclose(file_); }
  MetricsFile(const MetricsFile&) = delete;
  MetricsFile& operator=(const MetricsFile&) = delete;

  void Write(const std::string& json) {
    std::lock_guard<std::mutex> lock(mu_);
    std::fprintf(file_, "%s\n", json.c_str());
    std::fflush(file_);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::mutex mu_;
  std::FILE* file_ = nullptr;  // guarded by mu_
};

}  // namespace mtq

#endif  // MTQ_CORE_METRICS_H_
