// Paths that come from the network (a control command's argument) resolved
// inside the run folder, never outside it: a stranger's `export_prior` must
// not choose where a process writes.
#ifndef MTQ_CORE_RUN_PATH_H_
#define MTQ_CORE_RUN_PATH_H_

#include <string>

namespace mtq {

// `path` (relative to run_dir, or absolute) as an absolute path inside
// run_dir, or "" with *why set: empty, a ".." component, or a path that leaves
// the folder, also through a symbolic link in it (the existing part of the
// path is resolved). run_dir itself is no file to write.
std::string PathInsideRunDir(const std::string& run_dir, const std::string& path, std::string* why);

// The run's exports folder, relative to the run folder: the only place an
// export (a dataset written on a command from the network) may go, so that
// one never replaces the WAL, cluster.json, identities or checkpoints.
inline constexpr char kExportsDir[] = "data";
// PathInsideRunDir, further inside <run_dir>/data (itself no symbolic link)
// and named *.mtqd; "" with *why set otherwise.
std::string ExportPathInRunDir(const std::string& run_dir, const std::string& path,
                               std::string* why);

}  // namespace mtq

#endif  // MTQ_CORE_RUN_PATH_H_
