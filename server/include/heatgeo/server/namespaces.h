// Per-client namespaces over the content-addressed store.
//
// The API ID of a mesh is SHA-256("heatgeo-owner\n" + owner + "\n" +
// content ID), 64 hex like the content ID; for the implicit local owner ""
// (auth off) it is the content ID itself, so IDs, tests and docs of the
// single-user mode are unchanged. Two clients uploading the same file get two
// meshes; the stored blob and the prepared solver underneath are shared and
// reference-counted, so one client's DELETE never touches another's mesh.
//
// On disk, beside meshes/ (the shared blobs, storage.h):
//
//   owners/<owner>/<api id>.json   a reference: owner, content ID, created_at,
//                                  sizes. Its presence is the commit marker.
//   holders/<content id>/<owner>   empty file per owner holding the blob: the
//                                  reference count
//   locks/<xx>.lock                flock stripes by the content ID's first byte
//
// (<owner> is the client name, "_local" for ""; client names cannot start
// with '_'.) Each change to one content ID's references runs under its
// stripe's exclusive flock, which serialises threads and processes sharing
// the directory; every file is written whole and renamed, so no shared
// index file is ever read-modified-written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "heatgeo/server/file_io.h"
#include "heatgeo/server/registry.h"

namespace heatgeo::server {

struct MeshRef {
  std::string id;  // API ID
  std::string owner;
  std::string content_id;
  std::string created_at;
  std::uint64_t stored_bytes = 0;
  std::size_t vertices = 0;
};

struct NamespacedUpload {
  MeshRef ref;
  UploadOutcome content;  // content.created: this upload stored the blob
  bool created = false;   // this upload created the owner's reference
};

class Namespaces {
 public:
  // Files are written through `ops` (tests make them fail).
  Namespaces(std::filesystem::path root, Registry& registry, FileOps ops = FileOps::system());

  static std::string apiId(const std::string& owner, const std::string& content_id);

  // Gives every stored blob that nobody holds to the local owner "": data
  // directories from before namespaces keep their meshes under the same IDs.
  // Returns how many were adopted.
  std::size_t adoptUnheld();

  // The owner's mesh `id`, or nullopt: a foreign ID and an unknown one are
  // indistinguishable here.
  std::optional<MeshRef> resolve(const std::string& owner, const std::string& id) const;
  std::vector<MeshRef> list(const std::string& owner) const;
  std::vector<MeshRef> listAll() const;

  struct Usage {
    std::uint64_t meshes = 0;
    std::uint64_t stored_bytes = 0;
  };
  Usage usage(const std::string& owner) const;

  // Stores (or finds) the blob, then the owner's reference. When the owner
  // does not hold this mesh yet, `admit(stored_bytes)` runs first and may
  // throw (quotas). Throws what Registry::upload throws (DomainError
  // kOutOfSpace on a full disk); nothing is left held on failure. prepare = false stores without
  // preparing (Registry::store: behind a balancer the mesh's owner replica prepares it).
  // `cloud`: a point cloud's triangulation for its preparation, if at hand.
  NamespacedUpload upload(const std::string& owner, const core::Mesh& mesh,
                          const MeshOptions& options, const nlohmann::json& report,
                          Clock::time_point deadline,
                          const std::function<void(std::uint64_t)>& admit = {}, bool prepare = true,
                          const CloudPtr& cloud = {});

  // Drops the owner's reference; the blob and the prepared solver go with the
  // last one. False when the owner has no such mesh.
  bool remove(const std::string& owner, const std::string& id);

 private:
  std::filesystem::path ownerDir(const std::string& owner) const;
  std::filesystem::path refPath(const std::string& owner, const std::string& id) const;
  std::filesystem::path holderPath(const std::string& content_id, const std::string& owner) const;
  std::optional<MeshRef> readRef(const std::filesystem::path& path) const;
  std::vector<MeshRef> listDir(const std::filesystem::path& dir) const;
  void writeRef(const MeshRef& ref);
  void addHolder(const std::string& content_id, const std::string& owner);
  // Removes the holder; when none is left, the blob. Call under the lock.
  void dropHolder(const std::string& content_id, const std::string& owner);

  std::filesystem::path root_;
  Registry& registry_;
  FileOps ops_;
};

}  // namespace heatgeo::server
