// Durable file writes for the data directory (storage.cpp, namespaces.cpp),
// through one seam: the write and fsync calls are a FileOps that a test can
// replace to make them fail (ENOSPC) deterministically.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace heatgeo::server {

struct FileOps {
  // As ::write and ::fsync: -1 with errno set on failure.
  std::function<ssize_t(int fd, const void* data, std::size_t size)> write;
  std::function<int(int fd)> fsync;

  static FileOps system();  // the real calls
};

// Throws for a failed file operation: DomainError kOutOfSpace for ENOSPC and
// EDQUOT, core::Error(kIo) otherwise. The message names the path.
[[noreturn]] void throwFileError(const std::string& what, const std::filesystem::path& path,
                                 int err);

// Writes `bytes` to a new file in `tmp_dir` named after `target`, fsyncs it
// and returns its path. On failure nothing is left behind.
std::filesystem::path writeTemporary(const FileOps& ops, const std::filesystem::path& tmp_dir,
                                     const std::filesystem::path& target, std::string_view bytes);

// fsync of a file or directory by path.
void fsyncPath(const FileOps& ops, const std::filesystem::path& path);

// Unique within the process and between processes sharing a directory.
std::string uniqueSuffix();

}  // namespace heatgeo::server
