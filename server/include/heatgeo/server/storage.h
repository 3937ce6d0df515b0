// Durable, content-addressed mesh storage in the data directory:
//
//   <data>/meshes/<id>.mesh   canonical binary mesh (mesh_id.h)
//   <data>/meshes/<id>.json   metadata: options, validation report, sizes
//   <data>/tmp/               files being written
//
// A mesh is written as: .mesh into tmp/, fsync, rename into meshes/, then the
// same for .json, then fsync of meshes/. The .json is the commit marker: a
// mesh is visible only once its .json exists, which happens after its .mesh is
// durable, so a crash at any point never exposes a partial mesh. Names are
// content hashes and renames are atomic, so several replicas can share one
// directory: two writers of the same ID write identical .mesh bytes, and the
// .json is committed with link(), so exactly one of them creates it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "heatgeo/server/file_io.h"
#include "heatgeo/server/mesh_id.h"

namespace heatgeo::server {

struct StoredMeta {
  std::string id;
  MeshOptions options;
  nlohmann::json report;         // the validation report as the API returns it
  std::uint64_t mesh_bytes = 0;  // size of the .mesh file
  std::size_t vertices = 0;
  std::size_t faces = 0;
  std::string created_at;  // RFC 3339, UTC

  nlohmann::json toJson() const;
  static StoredMeta fromJson(const nlohmann::json& j);  // throws on a malformed document
};

class MeshStore {
 public:
  // Creates the directories when missing; throws core::Error(kIo) when it
  // cannot. Files are written through `ops` (tests make them fail).
  explicit MeshStore(std::filesystem::path root, FileOps ops = FileOps::system());

  // Writes mesh and metadata durably (see above). Returns once both are on
  // disk: true when this call committed the mesh, false when another writer
  // (this process or another replica) had committed the same ID first, in
  // which case the stored metadata is the other writer's.
  bool put(const StoredMeta& meta, std::string_view canonical_bytes);
  // The metadata of every committed mesh (malformed entries are skipped and
  // reported in `skipped`).
  std::vector<StoredMeta> list(std::vector<std::string>* skipped = nullptr) const;
  std::optional<StoredMeta> getMeta(const std::string& id) const;
  // Whether the commit marker (.json) exists: one stat(), cheap enough to run
  // on every query so that a delete by another replica is seen at once.
  bool isCommitted(const std::string& id) const;
  // The canonical bytes; throws core::Error(kIo) when missing or unreadable.
  std::string readMesh(const std::string& id) const;
  std::filesystem::path meshPath(const std::string& id) const;  // the .mesh file
  // Removes the mesh; false when it was not there.
  bool remove(const std::string& id);
  // Removes temporary files older than `age` (left by a crash).
  std::size_t cleanTemporaries(std::chrono::seconds age);

  const std::filesystem::path& root() const { return root_; }

 private:
  bool commit(const StoredMeta& meta, std::string_view canonical_bytes);
  void writeAtomically(const std::filesystem::path& target, std::string_view bytes);
  std::filesystem::path root_;
  std::filesystem::path meshes_;
  std::filesystem::path tmp_;
  FileOps ops_;
};

// The current time as RFC 3339 UTC ("2026-01-02T03:04:05Z").
std::string utcNow();

}  // namespace heatgeo::server
