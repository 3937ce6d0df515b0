#include "heatgeo/server/static_files.h"

#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <system_error>

namespace heatgeo::server {

namespace fs = std::filesystem;

fs::path defaultWebRoot() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "heatgeo" / "web";
    if (fs::is_regular_file(installed / "index.html", ec)) return installed;
  }
#ifdef HEATGEO_BUILD_WEB_ROOT
  // Run from the build tree (scripts/run.sh): the files the build made.
  const fs::path built = HEATGEO_BUILD_WEB_ROOT;
  if (fs::is_regular_file(built / "index.html", ec)) return built;
#endif
  return {};
}

std::string_view contentTypeFor(const fs::path& file) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 12> kTypes{{
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".svg", "image/svg+xml"},
      {".png", "image/png"},
      {".ico", "image/x-icon"},
      {".txt", "text/plain; charset=utf-8"},
      {".off", "text/plain; charset=utf-8"},
      {".wasm", "application/wasm"},
  }};
  const std::string ext = file.extension().string();
  for (const auto& [e, type] : kTypes) {
    if (e == ext) return type;
  }
  return "application/octet-stream";
}

StaticFiles::StaticFiles(fs::path root) {
  if (root.empty()) return;
  std::error_code ec;
  root_ = fs::canonical(root, ec);
  if (ec) root_.clear();
}

std::optional<HttpResponse> StaticFiles::serve(
    std::string_view url_path, const std::optional<std::string>& if_none_match) const {
  if (root_.empty() || url_path.empty() || url_path.front() != '/') return std::nullopt;
  // Build the relative path segment by segment, refusing anything that could
  // climb out or alias another name, before the file system sees it.
  fs::path rel;
  std::string_view rest = url_path.substr(1);
  while (!rest.empty()) {
    const auto slash = rest.find('/');
    const std::string_view segment = rest.substr(0, slash);
    if (segment.empty() && slash == std::string_view::npos) break;  // trailing slash
    if (segment.empty() || segment == "." || segment == ".." ||
        segment.find_first_of(std::string_view("\\\0", 2)) != std::string_view::npos) {
      return std::nullopt;
    }
    rel /= std::string(segment);
    if (slash == std::string_view::npos) break;
    rest = rest.substr(slash + 1);
  }
  std::error_code ec;
  fs::path file = root_ / rel;
  if (fs::is_directory(file, ec)) file /= "index.html";
  // Symlinks inside the root are fine; ones that resolve outside are not.
  const fs::path real = fs::canonical(file, ec);
  if (ec || !fs::is_regular_file(real, ec)) return std::nullopt;
  const auto [root_end, real_it] =
      std::mismatch(root_.begin(), root_.end(), real.begin(), real.end());
  if (root_end != root_.end()) return std::nullopt;

  const auto size = fs::file_size(real, ec);
  if (ec) return std::nullopt;
  const auto mtime =
      static_cast<std::uint64_t>(fs::last_write_time(real, ec).time_since_epoch().count());
  char tag[48];
  std::snprintf(tag, sizeof tag, "\"%llx-%llx\"", static_cast<unsigned long long>(size),
                static_cast<unsigned long long>(mtime));
  const std::string etag = tag;

  HttpResponse res;
  res.content_type = std::string(contentTypeFor(real));
  res.setHeader("ETag", etag);
  // File names carry no content hash, so browsers must revalidate; the ETag
  // makes that a 304 without a body.
  res.setHeader("Cache-Control", "no-cache");
  res.setHeader("X-Content-Type-Options", "nosniff");
  if (if_none_match && *if_none_match == etag) {
    res.status = 304;
    res.content_type.clear();
    return res;
  }
  std::ifstream in(real, std::ios::binary);
  if (!in) return std::nullopt;
  res.body.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  res.status = 200;
  return res;
}

}  // namespace heatgeo::server
