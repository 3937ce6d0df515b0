#include "heatgeo/server/file_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <random>

#include "heatgeo/error.h"
#include "heatgeo/server/domain_error.h"

namespace heatgeo::server {

namespace fs = std::filesystem;

FileOps FileOps::system() {
  FileOps ops;
  ops.write = [](int fd, const void* data, std::size_t size) { return ::write(fd, data, size); };
  ops.fsync = [](int fd) { return ::fsync(fd); };
  return ops;
}

void throwFileError(const std::string& what, const fs::path& path, int err) {
  const std::string message = what + " " + path.string() + ": " + std::strerror(err);
  if (err == ENOSPC || err == EDQUOT) throw DomainError(Fault::kOutOfSpace, message);
  throw core::Error(core::ErrorCode::kIo, message);
}

fs::path writeTemporary(const FileOps& ops, const fs::path& tmp_dir, const fs::path& target,
                        std::string_view bytes) {
  const fs::path tmp = tmp_dir / (target.filename().string() + "." + uniqueSuffix());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throwFileError("cannot create", tmp, errno);
  auto fail = [&](const char* what, int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throwFileError(what, tmp, err);
  };
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ops.write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", errno);
    }
    done += static_cast<std::size_t>(n);
  }
  if (ops.fsync(fd) != 0) fail("cannot fsync", errno);
  ::close(fd);
  return tmp;
}

void fsyncPath(const FileOps& ops, const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throwFileError("cannot open", path, errno);
  const int rc = ops.fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throwFileError("cannot fsync", path, err);
}

std::string uniqueSuffix() {
  static std::atomic<std::uint64_t> counter{0};
  static const std::uint64_t salt = std::random_device{}();
  return std::to_string(::getpid()) + "-" + std::to_string(salt % 1000000007) + "-" +
         std::to_string(counter.fetch_add(1));
}

}  // namespace heatgeo::server
