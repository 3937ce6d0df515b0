#include "heatgeo/server/namespaces.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "heatgeo/error.h"
#include "heatgeo/server/auth.h"
#include "heatgeo/server/file_io.h"

namespace heatgeo::server {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kLocalDir = "_local";
constexpr std::string_view kPending = ".pending.";

[[noreturn]] void ioFail(const std::string& what, const fs::path& path, int err = errno) {
  throwFileError(what, path, err);
}

void makeDirs(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throwFileError("cannot create", dir, ec.value());
}

// Writes `bytes` to a temporary file in `tmp`, fsyncs it and renames it over
// `target`, then fsyncs the target's directory.
void writeAtomically(const FileOps& ops, const fs::path& tmp, const fs::path& target,
                     std::string_view bytes) {
  const fs::path t = writeTemporary(ops, tmp, target, bytes);
  if (::rename(t.c_str(), target.c_str()) != 0) {
    const int err = errno;
    ::unlink(t.c_str());
    ioFail("cannot write", target, err);
  }
  fsyncPath(ops, target.parent_path());
}

void touchDurably(const FileOps& ops, const fs::path& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) ioFail("cannot create", path);
  ::close(fd);
  fsyncPath(ops, path.parent_path());
}

// An exclusive flock on one of 256 stripe files, chosen by the content ID's
// first byte. flock conflicts between open file descriptions, so it orders
// threads of this process (each opens its own) as well as other processes.
class StripeLock {
 public:
  StripeLock(const fs::path& root, const std::string& content_id) {
    const fs::path p = root / "locks" / (content_id.substr(0, 2) + ".lock");
    fd_ = ::open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) ioFail("cannot open", p);
    while (::flock(fd_, LOCK_EX) != 0) {
      if (errno != EINTR) {
        const int err = errno;
        ::close(fd_);
        ioFail("cannot lock", p, err);
      }
    }
  }
  ~StripeLock() { ::close(fd_); }  // closing the description releases the lock
  StripeLock(const StripeLock&) = delete;
  StripeLock& operator=(const StripeLock&) = delete;

 private:
  int fd_ = -1;
};

bool dirEmpty(const fs::path& dir) {
  std::error_code ec;
  return fs::is_empty(dir, ec) || ec;
}

}  // namespace

Namespaces::Namespaces(fs::path root, Registry& registry, FileOps ops)
    : root_(std::move(root)), registry_(registry), ops_(std::move(ops)) {
  makeDirs(root_ / "owners");
  makeDirs(root_ / "holders");
  makeDirs(root_ / "locks");
  makeDirs(root_ / "tmp");
}

std::string Namespaces::apiId(const std::string& owner, const std::string& content_id) {
  if (owner.empty()) return content_id;
  return sha256Hex("heatgeo-owner\n" + owner + "\n" + content_id);
}

fs::path Namespaces::ownerDir(const std::string& owner) const {
  return root_ / "owners" / (owner.empty() ? std::string(kLocalDir) : owner);
}

fs::path Namespaces::refPath(const std::string& owner, const std::string& id) const {
  return ownerDir(owner) / (id + ".json");
}

fs::path Namespaces::holderPath(const std::string& content_id, const std::string& owner) const {
  return root_ / "holders" / content_id / (owner.empty() ? std::string(kLocalDir) : owner);
}

std::optional<MeshRef> Namespaces::readRef(const fs::path& path) const {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    const auto j = nlohmann::json::parse(ss.str());
    if (j.at("version").get<int>() != 1) return std::nullopt;
    MeshRef r;
    r.id = j.at("id").get<std::string>();
    r.owner = j.at("owner").get<std::string>();
    r.content_id = j.at("content_id").get<std::string>();
    r.created_at = j.at("created_at").get<std::string>();
    r.stored_bytes = j.at("stored_bytes").get<std::uint64_t>();
    r.vertices = j.at("vertices").get<std::size_t>();
    // A reference is only what its name and owner say it is.
    if (path.stem().string() != r.id || !isValidMeshId(r.content_id) ||
        apiId(r.owner, r.content_id) != r.id) {
      return std::nullopt;
    }
    return r;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void Namespaces::writeRef(const MeshRef& ref) {
  makeDirs(ownerDir(ref.owner));
  const nlohmann::json j{{"version", 1},
                         {"id", ref.id},
                         {"owner", ref.owner},
                         {"content_id", ref.content_id},
                         {"created_at", ref.created_at},
                         {"stored_bytes", ref.stored_bytes},
                         {"vertices", ref.vertices}};
  writeAtomically(ops_, root_ / "tmp", refPath(ref.owner, ref.id), j.dump() + "\n");
}

void Namespaces::addHolder(const std::string& content_id, const std::string& owner) {
  makeDirs(root_ / "holders" / content_id);
  touchDurably(ops_, holderPath(content_id, owner));
}

void Namespaces::dropHolder(const std::string& content_id, const std::string& holder_name) {
  const fs::path dir = root_ / "holders" / content_id;
  const fs::path holder = dir / holder_name;
  if (::unlink(holder.c_str()) != 0 && errno != ENOENT) ioFail("cannot remove", holder);
  if (!dirEmpty(dir)) return;
  // The last holder: the blob and its prepared solver go.
  registry_.remove(content_id);
  std::error_code ec;
  fs::remove(dir, ec);
}

std::size_t Namespaces::adoptUnheld() {
  std::size_t adopted = 0;
  for (const auto& meta : registry_.list()) {
    if (!dirEmpty(root_ / "holders" / meta.id)) continue;
    StripeLock lock(root_, meta.id);
    if (!dirEmpty(root_ / "holders" / meta.id) || !registry_.find(meta.id)) continue;
    addHolder(meta.id, "");
    MeshRef ref{meta.id, "", meta.id, meta.created_at, meta.mesh_bytes, meta.vertices};
    if (!readRef(refPath("", meta.id))) writeRef(ref);
    ++adopted;
  }
  return adopted;
}

std::optional<MeshRef> Namespaces::resolve(const std::string& owner, const std::string& id) const {
  if (!isValidMeshId(id)) return std::nullopt;
  auto ref = readRef(refPath(owner, id));
  if (!ref || ref->owner != owner) return std::nullopt;
  if (!registry_.find(ref->content_id)) return std::nullopt;
  return ref;
}

std::vector<MeshRef> Namespaces::listDir(const fs::path& dir) const {
  std::vector<MeshRef> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const auto& p = entry.path();
    if (p.extension() != ".json" || !isValidMeshId(p.stem().string())) continue;
    if (auto r = readRef(p)) out.push_back(std::move(*r));
  }
  std::sort(out.begin(), out.end(), [](const MeshRef& a, const MeshRef& b) { return a.id < b.id; });
  return out;
}

std::vector<MeshRef> Namespaces::list(const std::string& owner) const {
  return listDir(ownerDir(owner));
}

std::vector<MeshRef> Namespaces::listAll() const {
  std::vector<MeshRef> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(root_ / "owners", ec)) {
    if (!entry.is_directory()) continue;
    auto part = listDir(entry.path());
    out.insert(out.end(), part.begin(), part.end());
  }
  return out;
}

Namespaces::Usage Namespaces::usage(const std::string& owner) const {
  Usage u;
  for (const auto& r : list(owner)) {
    ++u.meshes;
    u.stored_bytes += r.stored_bytes;
  }
  return u;
}

NamespacedUpload Namespaces::upload(const std::string& owner, const core::Mesh& mesh,
                                    const MeshOptions& options, const nlohmann::json& report,
                                    Clock::time_point deadline,
                                    const std::function<void(std::uint64_t)>& admit, bool prepare,
                                    const CloudPtr& cloud) {
  const std::string canonical = canonicalMeshBytes(mesh);
  const std::string cid = meshId(canonical, options);
  const std::string id = apiId(owner, cid);
  const std::string owner_dir = owner.empty() ? std::string(kLocalDir) : owner;
  // While the blob is being stored, a pending holder of this request keeps
  // any other owner's DELETE from removing it underneath.
  const std::string pending = owner_dir + std::string(kPending) + uniqueSuffix();
  {
    StripeLock lock(root_, cid);
    if (auto existing = readRef(refPath(owner, id))) {
      if (auto meta = registry_.find(cid)) {
        NamespacedUpload out;
        out.ref = *existing;
        out.content = {*meta, false, registry_.cache().bytesOf(cid).value_or(0), 0};
        return out;
      }
    }
    if (admit) admit(canonical.size());
    makeDirs(root_ / "holders" / cid);
    touchDurably(ops_, root_ / "holders" / cid / pending);
  }
  NamespacedUpload out;
  try {
    if (prepare) {
      out.content = registry_.upload(owner, mesh, canonical, cid, options, report, deadline, cloud);
    } else {
      auto stored = registry_.store(mesh, canonical, cid, options, report);
      out.content = {std::move(stored.meta), stored.created, 0, 0};
    }
  } catch (...) {
    StripeLock lock(root_, cid);
    dropHolder(cid, pending);
    throw;
  }
  StripeLock lock(root_, cid);
  if (auto existing = readRef(refPath(owner, id))) {
    out.ref = *existing;  // a concurrent upload of the same owner committed first
  } else {
    out.ref = {id, owner, cid, utcNow(), out.content.meta.mesh_bytes, out.content.meta.vertices};
    try {
      addHolder(cid, owner);
      writeRef(out.ref);  // the commit marker, last
    } catch (...) {
      // A reference that could not be written (a full disk) holds nothing:
      // the blob goes with the last holder, as after a DELETE.
      dropHolder(cid, owner_dir);
      dropHolder(cid, pending);
      throw;
    }
    out.created = true;
  }
  dropHolder(cid, pending);
  return out;
}

bool Namespaces::remove(const std::string& owner, const std::string& id) {
  if (!isValidMeshId(id)) return false;
  const auto ref = readRef(refPath(owner, id));
  if (!ref || ref->owner != owner) return false;
  StripeLock lock(root_, ref->content_id);
  const fs::path path = refPath(owner, id);
  // Uncommit first: a crash after this leaves a holder without a reference
  // (the blob is kept), never a reference without its blob.
  if (::unlink(path.c_str()) != 0) {
    if (errno == ENOENT) return false;  // removed meanwhile
    ioFail("cannot remove", path);
  }
  fsyncPath(ops_, path.parent_path());
  dropHolder(ref->content_id, owner.empty() ? std::string(kLocalDir) : owner);
  return true;
}

}  // namespace heatgeo::server
