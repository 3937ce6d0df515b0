#include "heatgeo/server/storage.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <random>
#include <sstream>

#include "heatgeo/error.h"
#include "heatgeo/server/file_io.h"

namespace heatgeo::server {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void ioFail(const std::string& what, const fs::path& path, int err = errno) {
  throwFileError(what, path, err);
}

std::string readWhole(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ioFail("cannot open", path);
  std::string data;
  in.seekg(0, std::ios::end);
  data.resize(static_cast<std::size_t>(in.tellg()));
  in.seekg(0);
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  if (!in) ioFail("cannot read", path);
  return data;
}

}  // namespace

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

nlohmann::json StoredMeta::toJson() const {
  return {{"version", 1},
          {"id", id},
          {"options",
           {{"time_factor", options.time_factor},
            {"boundary", boundaryName(options.boundary)},
            {"laplacian", laplacianName(options.laplacian)}}},
          {"report", report},
          {"mesh_bytes", mesh_bytes},
          {"vertices", vertices},
          {"faces", faces},
          {"created_at", created_at}};
}

StoredMeta StoredMeta::fromJson(const nlohmann::json& j) {
  StoredMeta m;
  if (j.at("version").get<int>() != 1) throw std::runtime_error("unknown metadata version");
  m.id = j.at("id").get<std::string>();
  m.options.time_factor = j.at("options").at("time_factor").get<double>();
  if (!parseBoundary(j.at("options").at("boundary").get<std::string>(), m.options.boundary)) {
    throw std::runtime_error("unknown boundary");
  }
  // Metadata written before the option existed: those meshes used cotan.
  const std::string laplacian = j.at("options").value("laplacian", std::string("cotan"));
  if (!parseLaplacian(laplacian, m.options.laplacian)) {
    throw std::runtime_error("unknown laplacian");
  }
  m.report = j.at("report");
  m.mesh_bytes = j.at("mesh_bytes").get<std::uint64_t>();
  m.vertices = j.at("vertices").get<std::size_t>();
  m.faces = j.at("faces").get<std::size_t>();
  m.created_at = j.at("created_at").get<std::string>();
  return m;
}

MeshStore::MeshStore(fs::path root, FileOps ops)
    : root_(std::move(root)), meshes_(root_ / "meshes"), tmp_(root_ / "tmp"), ops_(std::move(ops)) {
  std::error_code ec;
  fs::create_directories(meshes_, ec);
  if (!ec) fs::create_directories(tmp_, ec);
  if (ec) {
    throw core::Error(core::ErrorCode::kIo,
                      "cannot create data directory " + root_.string() + ": " + ec.message());
  }
}

void MeshStore::writeAtomically(const fs::path& target, std::string_view bytes) {
  const fs::path tmp = writeTemporary(ops_, tmp_, target, bytes);
  // tmp/ and meshes/ are on the same file system (both under root), so
  // rename is atomic: readers see the old state or the whole new file.
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    ioFail("cannot rename into", target, err);
  }
}

bool MeshStore::put(const StoredMeta& meta, std::string_view canonical_bytes) {
  const fs::path mesh = meshPath(meta.id);
  try {
    return commit(meta, canonical_bytes);
  } catch (...) {
    // A failed store (a full disk) leaves no orphan .mesh behind, unless
    // another writer committed the same ID meanwhile and so owns it.
    if (!isCommitted(meta.id)) ::unlink(mesh.c_str());
    throw;
  }
}

bool MeshStore::commit(const StoredMeta& meta, std::string_view canonical_bytes) {
  // Several replicas may store the same ID at once. The .mesh bytes are the
  // same for all of them, so the last rename wins harmlessly.
  writeAtomically(meshPath(meta.id), canonical_bytes);
  // The .mesh rename must be durable before the .json can commit it.
  fsyncPath(ops_, meshes_);
  // The .json differs between writers (created_at), and exactly one of them
  // must be told it created the mesh: link() creates the name only if it is
  // absent, atomically, also on NFS, where O_EXCL on a final name is not
  // reliable. A rename would silently replace another replica's commit.
  const fs::path json = meshes_ / (meta.id + ".json");
  const fs::path tmp = writeTemporary(ops_, tmp_, json, meta.toJson().dump(2) + "\n");
  const bool created = ::link(tmp.c_str(), json.c_str()) == 0;
  const int err = errno;
  ::unlink(tmp.c_str());
  if (!created && err != EEXIST) ioFail("cannot link into", json, err);
  fsyncPath(ops_, meshes_);
  return created;
}

std::vector<StoredMeta> MeshStore::list(std::vector<std::string>* skipped) const {
  std::vector<StoredMeta> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(meshes_, ec)) {
    const auto& p = entry.path();
    if (p.extension() != ".json") continue;
    const std::string id = p.stem().string();
    if (!isValidMeshId(id)) continue;
    try {
      auto meta = StoredMeta::fromJson(nlohmann::json::parse(readWhole(p)));
      if (meta.id != id) throw std::runtime_error("id does not match the file name");
      if (!fs::exists(meshes_ / (id + ".mesh"))) throw std::runtime_error("mesh file missing");
      out.push_back(std::move(meta));
    } catch (const std::exception& e) {
      if (skipped != nullptr) skipped->push_back(p.string() + ": " + e.what());
    }
  }
  if (ec) throw core::Error(core::ErrorCode::kIo, "cannot list " + meshes_.string());
  return out;
}

bool MeshStore::isCommitted(const std::string& id) const {
  if (!isValidMeshId(id)) return false;
  struct stat st {};
  return ::stat((meshes_ / (id + ".json")).c_str(), &st) == 0;
}

std::optional<StoredMeta> MeshStore::getMeta(const std::string& id) const {
  if (!isValidMeshId(id)) return std::nullopt;
  const fs::path p = meshes_ / (id + ".json");
  std::error_code ec;
  if (!fs::exists(p, ec)) return std::nullopt;
  // A delete racing an upload of the same ID on another replica can leave a
  // .json whose .mesh is gone; such a mesh is not visible (list() skips it
  // too), and the next upload of it restores the .mesh.
  if (!fs::exists(meshes_ / (id + ".mesh"), ec)) return std::nullopt;
  try {
    auto meta = StoredMeta::fromJson(nlohmann::json::parse(readWhole(p)));
    if (meta.id != id) return std::nullopt;
    return meta;
  } catch (const std::exception&) {
    return std::nullopt;  // removed meanwhile, or corrupt: not visible
  }
}

std::string MeshStore::readMesh(const std::string& id) const {
  return readWhole(meshPath(id));
}

fs::path MeshStore::meshPath(const std::string& id) const {
  return meshes_ / (id + ".mesh");
}

bool MeshStore::remove(const std::string& id) {
  if (!isValidMeshId(id)) return false;
  // Uncommit first (the .json), so a crash in between leaves an invisible
  // orphan .mesh rather than metadata pointing at nothing.
  const fs::path json = meshes_ / (id + ".json");
  const bool existed = ::unlink(json.c_str()) == 0;
  if (!existed && errno != ENOENT) ioFail("cannot remove", json);
  fsyncPath(ops_, meshes_);
  const fs::path mesh = meshes_ / (id + ".mesh");
  if (::unlink(mesh.c_str()) != 0 && errno != ENOENT) ioFail("cannot remove", mesh);
  return existed;
}

std::size_t MeshStore::cleanTemporaries(std::chrono::seconds age) {
  std::size_t removed = 0;
  std::error_code ec;
  const auto now = fs::file_time_type::clock::now();
  for (const auto& entry : fs::directory_iterator(tmp_, ec)) {
    std::error_code ec2;
    const auto mtime = fs::last_write_time(entry.path(), ec2);
    if (ec2 || now - mtime < age) continue;
    if (fs::remove(entry.path(), ec2)) ++removed;
  }
  return removed;
}

}  // namespace heatgeo::server
