// heatgeo keygen: a new API key for the server's --api-keys file (docs/security.md).
#include <openssl/evp.h>
#include <openssl/rand.h>

#include <array>
#include <cctype>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "heatgeo/error.h"

namespace heatgeo::cli {

namespace {

// RFC 4648 §5, without padding: URL- and header-safe.
std::string base64Url(const unsigned char* data, std::size_t n) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
  std::string out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (std::size_t i = 0; i < n; ++i) {
    acc = (acc << 8) | data[i];
    bits += 8;
    while (bits >= 6) {
      bits -= 6;
      out.push_back(kAlphabet[(acc >> bits) & 63]);
    }
  }
  if (bits > 0) out.push_back(kAlphabet[(acc << (6 - bits)) & 63]);
  return out;
}

std::string sha256Hex(const std::string& data) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(data.data(), data.size(), digest, &len, EVP_sha256(), nullptr) != 1) {
    throw std::runtime_error("SHA-256 failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned i = 0; i < len; ++i) {
    hex.push_back(kHex[digest[i] >> 4]);
    hex.push_back(kHex[digest[i] & 15]);
  }
  return hex;
}

// The server's rule (server/src/auth.cpp, isValidClientName): names become
// directory names in its data directory.
bool validName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const auto c = static_cast<unsigned char>(name[i]);
    if (!(std::isalnum(c) != 0 || (i > 0 && (c == '_' || c == '.' || c == '-')))) return false;
  }
  return true;
}

}  // namespace

int runKeygen(const KeygenArgs& args) {
  if (!validName(args.name)) {
    throw core::Error(core::ErrorCode::kInvalidInput,
                      "client name '" + args.name + "' is not [A-Za-z0-9][A-Za-z0-9_.-]{0,63}");
  }
  // 256 bits from OpenSSL's CSPRNG; "hg_" makes a leaked key recognizable to
  // secret scanners and to people.
  std::array<unsigned char, 32> bytes{};
  if (RAND_bytes(bytes.data(), static_cast<int>(bytes.size())) != 1) {
    throw std::runtime_error("the random number generator failed");
  }
  const std::string key = "hg_" + base64Url(bytes.data(), bytes.size());
  const nlohmann::json entry{
      {"name", args.name}, {"key_sha256", sha256Hex(key)}, {"role", args.role}};
  std::printf("%s\n%s\n", key.c_str(), entry.dump().c_str());
  std::fprintf(stderr,
               "line 1 is the key: give it to the client, it is not stored anywhere.\n"
               "line 2 goes into the \"clients\" array of the --api-keys file; then send the "
               "server SIGHUP.\n");
  return 0;
}

}  // namespace heatgeo::cli
