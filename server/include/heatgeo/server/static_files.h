// The web viewer's static files (web/, built into <build>/web/dist and
// installed to <prefix>/share/heatgeo/web), served at / by the service.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "heatgeo/server/http_types.h"

namespace heatgeo::server {

// The folder to serve when --web-root is not given: the installed files next
// to the executable (<exe>/../share/heatgeo/web), else the build tree's, else
// empty (no viewer; / answers 404 saying so).
std::filesystem::path defaultWebRoot();

// "text/html; charset=utf-8" for .html and so on; application/octet-stream
// for names it does not know.
std::string_view contentTypeFor(const std::filesystem::path& file);

class StaticFiles {
 public:
  // An empty root serves nothing.
  explicit StaticFiles(std::filesystem::path root);

  // The file a GET or HEAD of `url_path` names (already percent-decoded), or
  // nullopt when there is none. "/" and folders mean their index.html. Never
  // leaves the root: a path with a "..", "." or empty segment, a backslash or
  // a NUL byte names nothing, and neither does a symlink leading out.
  // Responses carry an ETag (size and mtime) and Cache-Control: no-cache, so
  // browsers revalidate and get 304 when `if_none_match` matches.
  std::optional<HttpResponse> serve(std::string_view url_path,
                                    const std::optional<std::string>& if_none_match) const;

  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path root_;  // canonical, or empty
};

}  // namespace heatgeo::server
