#include "heatgeo/server/auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <cctype>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

namespace heatgeo::server {

namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& message) {
  throw std::runtime_error(message);
}

int hexValue(char ch) {
  if (ch >= '0' && ch <= '9') return ch - '0';
  if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
  if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
  return -1;
}

std::uint64_t nonNegativeInteger(const json& v, const std::string& where) {
  if (!v.is_number_integer() && !v.is_number_unsigned()) fail(where + " must be an integer");
  if (v.is_number_integer() && v.get<std::int64_t>() < 0) fail(where + " must be >= 0");
  return v.get<std::uint64_t>();
}

double nonNegativeNumber(const json& v, const std::string& where) {
  if (!v.is_number()) fail(where + " must be a number");
  const double d = v.get<double>();
  if (!(d >= 0) || d > 1e9) fail(where + " must be between 0 and 1e9");
  return d;
}

// Fields present in `j` override `base`; unknown fields are errors (a typo in
// a security configuration must not silently mean "unlimited").
ClientLimits mergeLimits(ClientLimits base, const json& j, const std::string& where) {
  if (!j.is_object()) fail(where + " must be an object");
  for (const auto& [key, v] : j.items()) {
    const std::string at = where + "." + key;
    if (key == "max_meshes") {
      base.max_meshes = nonNegativeInteger(v, at);
    } else if (key == "max_stored_bytes") {
      base.max_stored_bytes = nonNegativeInteger(v, at);
    } else if (key == "max_vertices") {
      base.max_vertices = nonNegativeInteger(v, at);
    } else if (key == "requests_per_second") {
      base.requests_per_second = nonNegativeNumber(v, at);
    } else if (key == "burst") {
      base.burst = nonNegativeNumber(v, at);
    } else if (key == "max_concurrent_prepares") {
      base.max_concurrent_prepares = nonNegativeInteger(v, at);
    } else if (key == "max_inflight_queries") {
      base.max_inflight_queries = nonNegativeInteger(v, at);
    } else {
      fail(at + ": unknown limit");
    }
  }
  return base;
}

}  // namespace

std::string_view roleName(Role role) {
  switch (role) {
    case Role::kRead:
      return "read";
    case Role::kWrite:
      return "write";
    case Role::kAdmin:
      return "admin";
  }
  return "read";
}

std::optional<Role> parseRole(std::string_view name) {
  if (name == "read") return Role::kRead;
  if (name == "write") return Role::kWrite;
  if (name == "admin") return Role::kAdmin;
  return std::nullopt;
}

bool isValidClientName(std::string_view name) {
  if (name.empty() || name.size() > 64) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const auto c = static_cast<unsigned char>(name[i]);
    const bool ok = std::isalnum(c) != 0 || (i > 0 && (c == '_' || c == '.' || c == '-'));
    if (!ok) return false;
  }
  return true;
}

std::optional<std::string> bearerToken(std::string_view authorization) {
  constexpr std::string_view kScheme = "bearer ";
  if (authorization.size() <= kScheme.size()) return std::nullopt;
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(authorization[i])) != kScheme[i]) {
      return std::nullopt;
    }
  }
  std::string_view token = authorization.substr(kScheme.size());
  while (!token.empty() && token.front() == ' ') token.remove_prefix(1);
  while (!token.empty() && token.back() == ' ') token.remove_suffix(1);
  if (token.empty()) return std::nullopt;
  return std::string(token);
}

std::array<unsigned char, 32> sha256(std::string_view data) {
  std::array<unsigned char, 32> out{};
  unsigned int len = 0;
  if (EVP_Digest(data.data(), data.size(), out.data(), &len, EVP_sha256(), nullptr) != 1 ||
      len != out.size()) {
    throw std::runtime_error("SHA-256 failed");
  }
  return out;
}

std::string sha256Hex(std::string_view data) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned char b : sha256(data)) {
    hex.push_back(kHex[b >> 4]);
    hex.push_back(kHex[b & 15]);
  }
  return hex;
}

std::shared_ptr<const KeyTable> KeyTable::parse(std::string_view json_text,
                                                const ClientLimits& builtin_defaults) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    fail(std::string("not valid JSON: ") + e.what());
  }
  if (!doc.is_object()) fail("the key file must be a JSON object");
  for (const auto& [key, v] : doc.items()) {
    if (key != "clients" && key != "defaults" && key != "limits") {
      fail("unknown top-level field '" + key + "' (clients, defaults, limits)");
    }
  }
  auto table = std::make_shared<KeyTable>();
  table->defaults_ = builtin_defaults;
  if (doc.contains("defaults")) {
    table->defaults_ = mergeLimits(builtin_defaults, doc["defaults"], "defaults");
  }
  if (!doc.contains("clients") || !doc["clients"].is_array()) fail("'clients' must be an array");
  std::set<std::array<unsigned char, 32>> seen;
  std::size_t i = 0;
  for (const auto& c : doc["clients"]) {
    const std::string where = "clients[" + std::to_string(i++) + "]";
    if (!c.is_object()) fail(where + " must be an object");
    for (const auto& [key, v] : c.items()) {
      if (key != "name" && key != "key_sha256" && key != "role") {
        fail(where + ": unknown field '" + key + "'");
      }
    }
    if (!c.contains("name") || !c["name"].is_string()) fail(where + ".name must be a string");
    const std::string name = c["name"];
    if (!isValidClientName(name)) {
      fail(where + ".name '" + name + "' is not [A-Za-z0-9][A-Za-z0-9_.-]{0,63}");
    }
    if (!c.contains("key_sha256") || !c["key_sha256"].is_string()) {
      fail(where + ".key_sha256 must be a string");
    }
    const std::string hex = c["key_sha256"];
    if (hex.size() != 64) fail(where + ".key_sha256 must be 64 hex digits");
    Entry e{};
    for (std::size_t k = 0; k < 32; ++k) {
      const int hi = hexValue(hex[2 * k]);
      const int lo = hexValue(hex[2 * k + 1]);
      if (hi < 0 || lo < 0) fail(where + ".key_sha256 must be 64 hex digits");
      e.hash[k] = static_cast<unsigned char>(hi * 16 + lo);
    }
    if (!seen.insert(e.hash).second) fail(where + ": the same key appears twice");
    const std::string role = c.value("role", std::string("read"));
    const auto parsed = parseRole(role);
    if (!parsed) fail(where + ".role '" + role + "' is not read, write or admin");
    e.name = name;
    e.role = *parsed;
    table->entries_.push_back(std::move(e));
  }
  if (doc.contains("limits")) {
    if (!doc["limits"].is_object()) fail("'limits' must be an object keyed by client name");
    for (const auto& [name, l] : doc["limits"].items()) {
      bool known = false;
      for (const auto& e : table->entries_) known = known || e.name == name;
      if (!known) fail("limits." + name + ": no client has this name");
      table->limits_[name] = mergeLimits(table->defaults_, l, "limits." + name);
    }
  }
  return table;
}

std::shared_ptr<const KeyTable> KeyTable::load(const std::string& path,
                                               const ClientLimits& builtin_defaults) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot read the key file " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return parse(ss.str(), builtin_defaults);
  } catch (const std::exception& e) {
    fail(path + ": " + e.what());
  }
}

std::optional<Principal> KeyTable::authenticate(std::string_view key) const {
  const auto h = sha256(key);
  const Entry* match = nullptr;
  // Every entry is compared, whatever matched before: the time taken depends
  // only on the number of entries.
  for (const auto& e : entries_) {
    const bool equal = CRYPTO_memcmp(h.data(), e.hash.data(), h.size()) == 0;
    if (equal) match = &e;
  }
  if (match == nullptr) return std::nullopt;
  return Principal{match->name, match->role, limitsFor(match->name)};
}

const ClientLimits& KeyTable::limitsFor(const std::string& name) const {
  auto it = limits_.find(name);
  return it == limits_.end() ? defaults_ : it->second;
}

std::size_t KeyTable::clients() const {
  std::set<std::string> names;
  for (const auto& e : entries_) names.insert(e.name);
  return names.size();
}

Authenticator::Authenticator(std::string path, ClientLimits builtin_defaults)
    : path_(std::move(path)), builtin_(builtin_defaults), table_(KeyTable::load(path_, builtin_)) {}

std::shared_ptr<const KeyTable> Authenticator::table() const {
  std::lock_guard lock(mutex_);
  return table_;
}

bool Authenticator::reload(std::string* error) {
  try {
    auto fresh = KeyTable::load(path_, builtin_);
    std::lock_guard lock(mutex_);
    table_ = std::move(fresh);
    return true;
  } catch (const std::exception& e) {
    if (error != nullptr) *error = e.what();
    return false;
  }
}

}  // namespace heatgeo::server
