// resource_limits.cpp: the registry's errors for files that cannot load because augurd is out of
// open files or memory (augur.registry.106 and 107), naming the limit in force.
#include <sys/resource.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "loaders.hpp"

namespace augur::registry::detail {
namespace {

/// What augurd does about it, said after the reason.
std::string retry_note() {
  return "; the models already loaded keep serving, and augurd tries the file again every " +
         std::to_string(kResourceRetry.count()) + " s";
}

/// The soft limit of `resource` in `unit`s ("unlimited" when there is none).
std::string soft_limit(int resource, rlim_t unit, const char* suffix) {
  rlimit limit{};
  if (::getrlimit(resource, &limit) != 0) return "unknown";
  if (limit.rlim_cur == RLIM_INFINITY) return "unlimited";
  return std::to_string(limit.rlim_cur / unit) + suffix;
}

}  // namespace

bool is_out_of_files(int error_number) {
  return error_number == EMFILE || error_number == ENFILE;
}

Error out_of_files_error(const std::string& path, const std::string& action, int error_number) {
  const std::string why =
      error_number == EMFILE
          ? "too many open files (RLIMIT_NOFILE " + soft_limit(RLIMIT_NOFILE, 1, "") + ")"
          : std::string("the system's open-file table is full (ENFILE, fs.file-max)");
  return Error(kOutOfFilesId, path, "", action + ": " + why + retry_note());
}

Error out_of_memory_error(const std::string& path) {
  return Error(kOutOfMemoryId, path, "",
               "out of memory (RLIMIT_AS " + soft_limit(RLIMIT_AS, 1024 * 1024, " MiB") +
                   ") while loading" + retry_note());
}

}  // namespace augur::registry::detail
