// JSON meshes, in one of two shapes:
//   {"vertices": [[x, y, z], ...], "faces": [[i, j, k, ...], ...]}  (polygons allowed)
//   {"positions": [x0, y0, z0, ...], "indices": [i0, j0, k0, ...]}  (triangles)
//   {"points": [[x, y, z], ...]}  (a point cloud, where ReadLimits allow one)
// Other top-level keys are skipped. Parsed with nlohmann-json's SAX interface,
// so no DOM is built: memory stays a small multiple of the numbers read.
// nlohmann-json stays private to this file.
#include <nlohmann/json.hpp>
#include <string>

#include "io_internal.h"

namespace heatgeo::core::detail {
namespace {

constexpr std::string_view kFormat = "JSON";

enum class Key { kNone, kVertices, kFaces, kPositions, kIndices, kOther };

class Handler : public nlohmann::json_sax<nlohmann::json> {
 public:
  Handler(MeshBuilder& builder, std::size_t input_size)
      : builder_(builder), input_size_(input_size) {}

  bool null() override { return scalar("null"); }
  bool boolean(bool) override { return scalar("a boolean"); }
  bool string(string_t&) override { return scalar("a string"); }
  bool binary(binary_t&) override { return scalar("binary data"); }
  bool number_integer(number_integer_t v) override { return integer(v); }
  bool number_unsigned(number_unsigned_t v) override {
    if (v > static_cast<std::uint64_t>(INT64_MAX)) {
      if (skip_ == 0 && (key_ == Key::kFaces || key_ == Key::kIndices))
        fail(ErrorCode::kInvalidMesh, path() + " is a vertex index out of range");
      return real(static_cast<double>(v));
    }
    return integer(static_cast<std::int64_t>(v));
  }
  bool number_float(number_float_t v, const string_t&) override {
    if (skip_ == 0 && (key_ == Key::kFaces || key_ == Key::kIndices))
      fail(ErrorCode::kInvalidInput, path() + " is not an integer vertex index");
    return real(v);
  }

  bool start_object(std::size_t) override {
    if (skip_ > 0 || (depth_ == 1 && key_ == Key::kOther)) return enterSkip();
    if (depth_ != 0)
      fail(ErrorCode::kInvalidInput, path() + ": expected a number or array, found an object");
    ++depth_;
    return true;
  }
  bool end_object() override {
    if (skip_ > 0) return leaveSkip();
    --depth_;
    return true;
  }
  bool key(string_t& k) override {
    if (skip_ > 0) return true;
    // {"points": [[x, y, z], ...]}: a point cloud, read as vertices alone.
    if (k == "points" || (k == "vertices" && points_)) {
      if (points_ || seen_[static_cast<int>(Key::kVertices)])
        fail(ErrorCode::kInvalidInput, "\"points\" appears twice or with \"vertices\"");
      points_ = true;
      key_ = Key::kVertices;
      return true;
    }
    Key parsed = k == "vertices"    ? Key::kVertices
                 : k == "faces"     ? Key::kFaces
                 : k == "positions" ? Key::kPositions
                 : k == "indices"   ? Key::kIndices
                                    : Key::kOther;
    if (parsed != Key::kOther) {
      if (seen_[static_cast<int>(parsed)])
        fail(ErrorCode::kInvalidInput, "the key \"" + k + "\" appears twice");
      seen_[static_cast<int>(parsed)] = true;
    }
    key_ = parsed;
    return true;
  }
  bool start_array(std::size_t) override {
    if (skip_ > 0 || (depth_ == 1 && key_ == Key::kOther)) return enterSkip();
    if (depth_ == 0) fail(ErrorCode::kInvalidInput, "the top level must be an object");
    const bool nested = key_ == Key::kVertices || key_ == Key::kFaces;
    if (depth_ == 1) {
      ++depth_;
      return true;
    }
    if (depth_ == 2 && nested) {
      ++depth_;
      item_size_ = 0;
      if (key_ == Key::kFaces) polygon_start_ = indices_.size();
      return true;
    }
    fail(ErrorCode::kInvalidInput, path() + ": unexpected nested array");
  }
  bool end_array() override {
    if (skip_ > 0) return leaveSkip();
    if (depth_ == 3) {
      if (key_ == Key::kVertices) {
        if (item_size_ != 3)
          fail(ErrorCode::kInvalidInput, "vertices[" + std::to_string(items_) + "] has " +
                                             std::to_string(item_size_) +
                                             " coordinates, expected 3");
        builder_.addVertex(pending_[0], pending_[1], pending_[2], Where{});
      } else {
        polygon_sizes_.push_back(indices_.size() - polygon_start_);
      }
      ++items_;
    } else if (depth_ == 2) {
      if (key_ == Key::kPositions && item_size_ % 3 != 0)
        fail(ErrorCode::kInvalidInput, "positions has " + std::to_string(items_ * 3 + item_size_) +
                                           " numbers, not a multiple of 3");
      if (key_ == Key::kIndices && item_size_ % 3 != 0)
        fail(ErrorCode::kInvalidInput,
             "indices has " + std::to_string(indices_.size()) + " numbers, not a multiple of 3");
      items_ = 0;
      item_size_ = 0;
      key_ = Key::kNone;
    }
    --depth_;
    return true;
  }

  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& ex) override {
    std::string what = ex.what();
    // Drop nlohmann's "[json.exception.parse_error.101] " prefix.
    if (std::size_t close = what.find("] "); close != std::string::npos) what.erase(0, close + 2);
    // nlohmann counts the end of input as one past the last byte.
    position = std::min(position, input_size_);
    // 406: a number too large for a double, i.e. an infinite coordinate, the
    // same kInvalidMesh every other format gives a non-finite coordinate.
    if (ex.id == 406)
      builder_.fail(ErrorCode::kInvalidMesh, Where::byte(position), "non-finite number: " + what);
    builder_.fail(ErrorCode::kInvalidInput, Where::byte(position), what);
  }

  void finish() {
    if (points_) {
      for (Key k : {Key::kFaces, Key::kPositions, Key::kIndices}) {
        if (seen_[static_cast<int>(k)])
          fail(ErrorCode::kInvalidInput, "\"points\" is a point cloud: it takes no faces");
      }
      return;
    }
    const bool nested =
        seen_[static_cast<int>(Key::kVertices)] || seen_[static_cast<int>(Key::kFaces)];
    const bool flat =
        seen_[static_cast<int>(Key::kPositions)] || seen_[static_cast<int>(Key::kIndices)];
    if (nested && flat)
      fail(ErrorCode::kInvalidInput,
           "mixes \"vertices\"/\"faces\" with \"positions\"/\"indices\"; use one pair");
    if (nested &&
        !(seen_[static_cast<int>(Key::kVertices)] && seen_[static_cast<int>(Key::kFaces)]))
      fail(ErrorCode::kInvalidInput, "needs both \"vertices\" and \"faces\"");
    if (flat &&
        !(seen_[static_cast<int>(Key::kPositions)] && seen_[static_cast<int>(Key::kIndices)]))
      fail(ErrorCode::kInvalidInput, "needs both \"positions\" and \"indices\"");
    if (!nested && !flat)
      fail(ErrorCode::kInvalidInput,
           "no \"vertices\"/\"faces\" or \"positions\"/\"indices\" keys in the top-level object");
    const std::uint64_t nv = builder_.numVertices();
    if (flat) {
      builder_.reserve(0, indices_.size() / 3);
      for (std::size_t f = 0; f + 2 < indices_.size(); f += 3)
        builder_.addPolygon(&indices_[f], 3, f / 3, nv, Where{});
    } else {
      builder_.reserve(0, polygon_sizes_.size());
      std::size_t offset = 0;
      for (std::size_t f = 0; f < polygon_sizes_.size(); ++f) {
        builder_.addPolygon(indices_.data() + offset, polygon_sizes_[f], f, nv, Where{});
        offset += polygon_sizes_[f];
      }
    }
  }

 private:
  [[noreturn]] void fail(ErrorCode code, const std::string& message) {
    builder_.fail(code, Where{}, message);
  }
  std::string path() const {
    if (depth_ == 0) return "the top-level value";
    std::string name = key_ == Key::kVertices    ? "vertices"
                       : key_ == Key::kFaces     ? "faces"
                       : key_ == Key::kPositions ? "positions"
                       : key_ == Key::kIndices   ? "indices"
                                                 : "a value";
    if (depth_ == 2) {
      const std::size_t at = key_ == Key::kPositions ? items_ * 3 + item_size_
                             : key_ == Key::kIndices ? indices_.size()
                                                     : items_;
      name.append(1, '[').append(std::to_string(at)).append(1, ']');
    } else if (depth_ == 3) {
      name.append(1, '[').append(std::to_string(items_)).append("][");
      name.append(std::to_string(item_size_)).append(1, ']');
    }
    return name;
  }
  bool enterSkip() {
    ++skip_;
    return true;
  }
  bool leaveSkip() {
    --skip_;
    return true;
  }
  bool scalar(const char* what) {
    if (skip_ > 0 || (depth_ == 1 && key_ == Key::kOther)) return true;
    if (depth_ == 0) fail(ErrorCode::kInvalidInput, "the top level must be an object");
    fail(ErrorCode::kInvalidInput, path() + " is " + what + ", expected a number");
  }
  // A number where the state says one may stand.
  bool where(bool& flat_value) {
    if (skip_ > 0 || (depth_ == 1 && key_ == Key::kOther)) return false;
    const bool nested = key_ == Key::kVertices || key_ == Key::kFaces;
    if (nested ? depth_ != 3 : depth_ != 2)
      fail(ErrorCode::kInvalidInput, path() + ": expected an array, found a number");
    flat_value = !nested;
    return true;
  }
  bool real(double v) {
    bool flat = false;
    if (!where(flat)) return true;
    if (key_ == Key::kVertices) {
      if (item_size_ < 3) pending_[item_size_] = v;
      ++item_size_;
    } else {  // positions
      pending_[item_size_] = v;
      if (++item_size_ == 3) {
        builder_.addVertex(pending_[0], pending_[1], pending_[2], Where{});
        item_size_ = 0;
        ++items_;
      }
    }
    return true;
  }
  bool integer(std::int64_t v) {
    if (key_ == Key::kVertices || key_ == Key::kPositions) return real(static_cast<double>(v));
    bool flat = false;
    if (!where(flat)) return true;
    indices_.push_back(v);
    ++item_size_;
    if (flat && item_size_ == 3) item_size_ = 0;
    return true;
  }

  MeshBuilder& builder_;
  std::size_t input_size_;
  int depth_ = 0;         // 1: in the top object, 2: in a key's array, 3: in an item
  std::size_t skip_ = 0;  // nesting depth inside a skipped value
  Key key_ = Key::kNone;
  bool seen_[6] = {};
  bool points_ = false;        // the "points" key was read
  std::size_t items_ = 0;      // items completed in the current array
  std::size_t item_size_ = 0;  // numbers in the current item (flat: mod 3)
  double pending_[3] = {0, 0, 0};
  std::vector<std::int64_t> indices_;
  std::vector<std::size_t> polygon_sizes_;
  std::size_t polygon_start_ = 0;
};

}  // namespace

ReadResult readJson(std::string_view bytes, const ReadLimits& limits) {
  MeshBuilder builder(kFormat, limits);
  Handler handler(builder, bytes.size());
  nlohmann::json::sax_parse(bytes.begin(), bytes.end(), &handler);
  handler.finish();
  return builder.finish(MeshFormat::kJson);
}

std::string writeJson(const Mesh& mesh) {
  std::string out;
  out.reserve(mesh.vertices.size() * 64 + mesh.faces.size() * 30 + 32);
  out += "{\"vertices\": [";
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (i) out += ", ";
    out += '[';
    for (int k = 0; k < 3; ++k) {
      if (k) out += ", ";
      appendDouble(out, mesh.vertices[i][k]);
    }
    out += ']';
  }
  out += "],\n \"faces\": [";
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    if (i) out += ", ";
    out += '[';
    for (int k = 0; k < 3; ++k) {
      if (k) out += ", ";
      appendUint(out, mesh.faces[i][k]);
    }
    out += ']';
  }
  out += "]}\n";
  return out;
}

}  // namespace heatgeo::core::detail
