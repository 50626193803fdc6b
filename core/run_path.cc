#include "core/run_path.h"

#include <filesystem>
#include <system_error>

namespace mtq {

std::string PathInsideRunDir(const std::string& run_dir, const std::string& path,
                             std::string* why) {
  namespace fs = std::filesystem;
  if (path.empty()) {
    *why = "empty path";
    return "";
  }
  const fs::path p(path);
  for (const auto& part : p)
    if (part == "..") {
      *why = "'..' in the path";
      return "";
    }
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(fs::absolute(run_dir), ec);
  if (ec) {
    *why = "the run folder " + run_dir + ": " + ec.message();
    return "";
  }
  const fs::path full = fs::weakly_canonical(p.is_absolute() ? p : root / p, ec);
  if (ec) {
    *why = ec.message();
    return "";
  }
  // Component-wise: /run/a-other is not inside /run/a.
  auto r = root.begin(), f = full.begin();
  for (; r != root.end() && f != full.end(); ++r, ++f)
    if (*r != *f) break;
  if (r != root.end() || f == full.end()) {
    *why = "outside the run folder " + root.string() +
           (full.string() != (p.is_absolute() ? p : root / p).lexically_normal().string()
                ? " (through a symbolic link)"
                : "");
    return "";
  }
  return full.string();
}

std::string ExportPathInRunDir(const std::string& run_dir, const std::string& path,
                               std::string* why) {
  namespace fs = std::filesystem;
  const std::string full = PathInsideRunDir(run_dir, path, why);
  if (full.empty()) return "";
  std::error_code ec;
  const fs::path exports = fs::weakly_canonical(fs::absolute(run_dir), ec) / kExportsDir;
  if (fs::is_symlink(exports, ec)) {
    *why = "the exports folder " + exports.string() + " is a symbolic link";
    return "";
  }
  if (PathInsideRunDir(exports.string(), full, why).empty()) {
    *why = "not in the exports folder " + exports.string();
    return "";
  }
  if (fs::path(full).extension() != ".mtqd") {
    *why = "an export's name ends in .mtqd";
    return "";
  }
  return full;
}

}  // namespace mtq
