// API keys. Off by default (one local user on loopback); on with
// --api-keys FILE, a JSON document
//
//   {"clients":  [{"name": "acme", "key_sha256": "<64 hex>", "role": "read|write|admin"}, ...],
//    "defaults": {<limits>},                  optional, server-wide defaults
//    "limits":   {"acme": {<limits>}, ...}}   optional, per client name
//
// Several entries may share a name: they are keys of one client (one
// namespace), e.g. a read key for a web frontend and a write key for a back
// office. Only SHA-256 hashes of the keys are stored; a presented key is
// hashed and compared with every entry in constant time (CRYPTO_memcmp, no
// early exit), so timing says nothing about which or how many bytes matched.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace heatgeo::server {

// Ordered: each role may do everything the ones below it may.
enum class Role { kRead = 0, kWrite = 1, kAdmin = 2 };
std::string_view roleName(Role role);
std::optional<Role> parseRole(std::string_view name);

// Per-client limits; 0 means unlimited. See docs/security.md.
struct ClientLimits {
  std::uint64_t max_meshes = 0;             // meshes held
  std::uint64_t max_stored_bytes = 0;       // canonical bytes of the meshes held
  std::uint64_t max_vertices = 0;           // per mesh (the server's --max-vertices still applies)
  double requests_per_second = 0;           // token bucket refill rate
  double burst = 0;                         // bucket size; 0: max(1, requests_per_second)
  std::size_t max_concurrent_prepares = 0;  // uploads being prepared (queued or running)
  std::size_t max_inflight_queries = 0;     // distance queries waiting or solving
};

// Who is calling. `name` is the namespace; "" is the implicit local client of
// the auth-off mode (full rights, no limits).
struct Principal {
  std::string name;
  Role role = Role::kAdmin;
  ClientLimits limits;

  static Principal local() { return {}; }
};

// The parsed key file: immutable, shared by requests, swapped whole on reload.
class KeyTable {
 public:
  // Throws std::runtime_error naming the problem (file, entry, field).
  static std::shared_ptr<const KeyTable> parse(std::string_view json_text,
                                               const ClientLimits& builtin_defaults);
  static std::shared_ptr<const KeyTable> load(const std::string& path,
                                              const ClientLimits& builtin_defaults);

  // The client holding `key`, or nullopt.
  std::optional<Principal> authenticate(std::string_view key) const;
  const ClientLimits& limitsFor(const std::string& name) const;
  std::size_t keys() const { return entries_.size(); }
  std::size_t clients() const;

 private:
  struct Entry {
    std::array<unsigned char, 32> hash;
    std::string name;
    Role role;
  };
  std::vector<Entry> entries_;
  ClientLimits defaults_;
  std::map<std::string, ClientLimits> limits_;
};

// The current key table of a running server (null when auth is off).
class Authenticator {
 public:
  // Loads `path`; throws std::runtime_error when it cannot.
  Authenticator(std::string path, ClientLimits builtin_defaults);
  std::shared_ptr<const KeyTable> table() const;
  // Re-reads the file. On failure keeps the old table and returns false with
  // the reason in `error`; requests in flight keep the table they started with.
  bool reload(std::string* error);
  const std::string& path() const { return path_; }

 private:
  const std::string path_;
  const ClientLimits builtin_;
  mutable std::mutex mutex_;
  std::shared_ptr<const KeyTable> table_;
};

// [A-Za-z0-9][A-Za-z0-9_.-]{0,63}: names become directory names.
bool isValidClientName(std::string_view name);
// The token of "Bearer <token>" (scheme case-insensitive), nullopt otherwise.
std::optional<std::string> bearerToken(std::string_view authorization);
// Raw and hex SHA-256.
std::array<unsigned char, 32> sha256(std::string_view data);
std::string sha256Hex(std::string_view data);

}  // namespace heatgeo::server
