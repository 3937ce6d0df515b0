// PLY (Turk's polygon file format): ascii, binary_little_endian and
// binary_big_endian. Reads the "vertex" element's x, y, z (any scalar type)
// and the "face" element's list named vertex_indices or vertex_index (any
// integer count and index type); every other property, list or element is
// skipped. Binary data must end exactly where the header says it does.
//
// Our own parser: Debian packages no PLY reader (happly, tinyply, rply and
// miniply are not in Debian 12), and we need bounded, located errors.
#include <string>
#include <type_traits>

#include "io_internal.h"

namespace heatgeo::core::detail {
namespace {

constexpr std::string_view kFormat = "PLY";

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::size_t sizeOf(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUint8:
      return 1;
    case Type::kInt16:
    case Type::kUint16:
      return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
  }
  return 0;
}

bool isInteger(Type t) {
  return t != Type::kFloat32 && t != Type::kFloat64;
}

bool typeFromName(std::string_view n, Type& t) {
  if (n == "char" || n == "int8")
    t = Type::kInt8;
  else if (n == "uchar" || n == "uint8")
    t = Type::kUint8;
  else if (n == "short" || n == "int16")
    t = Type::kInt16;
  else if (n == "ushort" || n == "uint16")
    t = Type::kUint16;
  else if (n == "int" || n == "int32")
    t = Type::kInt32;
  else if (n == "uint" || n == "uint32")
    t = Type::kUint32;
  else if (n == "float" || n == "float32")
    t = Type::kFloat32;
  else if (n == "double" || n == "float64")
    t = Type::kFloat64;
  else
    return false;
  return true;
}

struct Property {
  std::string name;
  bool is_list = false;
  Type count_type = Type::kUint8;  // lists only
  Type type = Type::kFloat32;      // the scalar, or a list's item type
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::uint64_t header_line = 0;
  std::vector<Property> properties;
};

enum class Encoding { kAscii, kLittle, kBig };

template <typename T>
T loadAs(const unsigned char* p, bool big) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (big != (std::endian::native == std::endian::big))
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

// A scalar of PLY type `t` at `p`, converted to R (double for coordinates,
// int64 for list counts and indices: every PLY integer type fits).
template <class R>
R load(Type t, const unsigned char* p, bool big) {
  switch (t) {
    case Type::kInt8:
      return static_cast<R>(static_cast<std::int8_t>(*p));
    case Type::kUint8:
      return static_cast<R>(*p);
    case Type::kInt16:
      return static_cast<R>(loadAs<std::int16_t>(p, big));
    case Type::kUint16:
      return static_cast<R>(loadAs<std::uint16_t>(p, big));
    case Type::kInt32:
      return static_cast<R>(loadAs<std::int32_t>(p, big));
    case Type::kUint32:
      return static_cast<R>(loadAs<std::uint32_t>(p, big));
    case Type::kFloat32:
    case Type::kFloat64:
      // Counts and indices are integer types (checked in the header), and a
      // float-to-integer conversion out of range would be undefined.
      if constexpr (std::is_integral_v<R>) return R{};
      return t == Type::kFloat32 ? static_cast<R>(loadAs<float>(p, big))
                                 : static_cast<R>(loadAs<double>(p, big));
  }
  return R{};
}

bool inRange(Type t, std::int64_t v) {
  switch (t) {
    case Type::kInt8:
      return v >= -128 && v <= 127;
    case Type::kUint8:
      return v >= 0 && v <= 255;
    case Type::kInt16:
      return v >= -32768 && v <= 32767;
    case Type::kUint16:
      return v >= 0 && v <= 65535;
    case Type::kInt32:
      return v >= INT32_MIN && v <= INT32_MAX;
    case Type::kUint32:
      return v >= 0 && v <= static_cast<std::int64_t>(UINT32_MAX);
    default:
      return true;
  }
}

struct Header {
  Encoding encoding = Encoding::kAscii;
  std::vector<Element> elements;
  std::size_t data_offset = 0;
  std::uint64_t data_line = 0;  // the line the ascii body starts on
};

Header parseHeader(std::string_view bytes, MeshBuilder& builder) {
  Header h;
  std::size_t pos = 0;
  std::uint64_t line_no = 0;
  bool have_format = false;
  auto next_line = [&](std::string_view& line) {
    if (pos >= bytes.size()) return false;
    std::size_t nl = bytes.find('\n', pos);
    if (nl == std::string_view::npos) return false;  // the header ends with a newline
    line = bytes.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = nl + 1;
    ++line_no;
    return true;
  };
  std::string_view line;
  if (!next_line(line) || line != "ply")
    builder.fail(ErrorCode::kInvalidInput, Where::line(1), "the first line is not 'ply'");
  for (;;) {
    if (!next_line(line))
      builder.fail(ErrorCode::kInvalidInput, Where::line(line_no + 1),
                   "truncated header: no end_header");
    const Where where = Where::line(line_no);
    Tokens tokens(line);
    std::string_view keyword = tokens.next();
    if (keyword == "end_header") {
      if (!tokens.empty()) builder.fail(ErrorCode::kInvalidInput, where, "text after end_header");
      break;
    }
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      std::string_view enc = tokens.next(), version = tokens.next();
      if (have_format) builder.fail(ErrorCode::kInvalidInput, where, "a second format line");
      if (enc == "ascii")
        h.encoding = Encoding::kAscii;
      else if (enc == "binary_little_endian")
        h.encoding = Encoding::kLittle;
      else if (enc == "binary_big_endian")
        h.encoding = Encoding::kBig;
      else
        builder.fail(ErrorCode::kUnsupportedFormat, where, "unknown encoding " + quoted(enc));
      if (version != "1.0" || !tokens.empty())
        builder.fail(ErrorCode::kUnsupportedFormat, where, "only PLY version 1.0 is supported");
      have_format = true;
    } else if (keyword == "element") {
      Element e;
      e.name = std::string(tokens.next());
      std::string_view count = tokens.next();
      std::int64_t n = 0;
      if (e.name.empty() || !parseInt(count, n) || n < 0 || !tokens.empty())
        builder.fail(ErrorCode::kInvalidInput, where, "expected 'element <name> <count>'");
      e.count = static_cast<std::uint64_t>(n);
      e.header_line = line_no;
      h.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (h.elements.empty())
        builder.fail(ErrorCode::kInvalidInput, where, "a property before any element");
      Property p;
      std::string_view type = tokens.next();
      if (type == "list") {
        p.is_list = true;
        std::string_view ct = tokens.next(), it = tokens.next();
        if (!typeFromName(ct, p.count_type) || !typeFromName(it, p.type))
          builder.fail(ErrorCode::kInvalidInput, where, "unknown list types in " + quoted(line));
        if (!isInteger(p.count_type))
          builder.fail(ErrorCode::kInvalidInput, where, "a list count must have an integer type");
      } else if (!typeFromName(type, p.type)) {
        builder.fail(ErrorCode::kInvalidInput, where, "unknown property type " + quoted(type));
      }
      p.name = std::string(tokens.next());
      if (p.name.empty() || !tokens.empty())
        builder.fail(ErrorCode::kInvalidInput, where, "expected 'property <type> <name>'");
      h.elements.back().properties.push_back(std::move(p));
    } else {
      builder.fail(ErrorCode::kInvalidInput, where, "unknown header line " + quoted(keyword));
    }
  }
  if (!have_format) builder.fail(ErrorCode::kInvalidInput, Where::line(line_no), "no format line");
  h.data_offset = pos;
  h.data_line = line_no + 1;
  return h;
}

// What the reader needs from the vertex and face elements.
struct Layout {
  const Element* vertex = nullptr;
  int xyz[3] = {-1, -1, -1};  // property indices of x, y, z
  const Element* face = nullptr;
  int indices = -1;  // property index of vertex_indices / vertex_index
};

Layout findLayout(const Header& h, MeshBuilder& builder) {
  Layout l;
  for (const Element& e : h.elements) {
    const Where where = Where::line(e.header_line);
    if (e.name == "vertex") {
      if (l.vertex) builder.fail(ErrorCode::kInvalidInput, where, "a second vertex element");
      l.vertex = &e;
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const Property& p = e.properties[i];
        int axis = p.name == "x" ? 0 : p.name == "y" ? 1 : p.name == "z" ? 2 : -1;
        if (axis < 0) continue;
        if (p.is_list)
          builder.fail(ErrorCode::kInvalidInput, where, "vertex property " + p.name + " is a list");
        if (l.xyz[axis] >= 0)
          builder.fail(ErrorCode::kInvalidInput, where, "vertex property " + p.name + " twice");
        l.xyz[axis] = static_cast<int>(i);
      }
      if (l.xyz[0] < 0 || l.xyz[1] < 0 || l.xyz[2] < 0)
        builder.fail(ErrorCode::kInvalidInput, where, "the vertex element lacks x, y or z");
    } else if (e.name == "face") {
      if (l.face) builder.fail(ErrorCode::kInvalidInput, where, "a second face element");
      l.face = &e;
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const Property& p = e.properties[i];
        if (p.name != "vertex_indices" && p.name != "vertex_index") continue;
        if (l.indices >= 0)
          builder.fail(ErrorCode::kInvalidInput, where,
                       "two vertex index lists in the face element");
        if (!p.is_list || !isInteger(p.type))
          builder.fail(ErrorCode::kInvalidInput, where,
                       "face property " + p.name + " must be a list of integers");
        l.indices = static_cast<int>(i);
      }
      if (l.indices < 0)
        builder.fail(ErrorCode::kInvalidInput, where,
                     "the face element has no vertex_indices (or vertex_index) list");
    }
  }
  if (!l.vertex) builder.fail(ErrorCode::kInvalidInput, Where::line(1), "no vertex element");
  return l;
}

void readBinary(std::string_view bytes, const Header& h, const Layout& layout,
                MeshBuilder& builder) {
  const bool big = h.encoding == Encoding::kBig;
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t pos = h.data_offset;
  const std::uint64_t nv = layout.vertex->count;
  std::vector<std::int64_t> polygon;

  for (const Element& e : h.elements) {
    const bool is_vertex = &e == layout.vertex, is_face = &e == layout.face;
    std::uint64_t min_record = 0;
    bool fixed = true;
    for (const Property& p : e.properties) {
      min_record += sizeOf(p.is_list ? p.count_type : p.type);
      fixed = fixed && !p.is_list;
    }
    const std::uint64_t limit = is_vertex ? builder.limits().max_vertices
                                : is_face ? builder.limits().max_faces
                                          : UINT64_MAX;
    checkDeclaredCount(kFormat, Where::byte(pos), "'" + e.name + "' records", e.count, limit,
                       bytes.size() - pos, min_record);
    if (min_record == 0) continue;  // no properties: no data
    if (is_vertex) builder.reserve(e.count, 0);
    // Empty lists pass the size check but add no triangle: reserve for
    // records holding at least a triangle.
    if (is_face)
      builder.reserve(
          0, std::min<std::uint64_t>(
                 e.count, (bytes.size() - pos) /
                              (min_record + 3 * sizeOf(e.properties[layout.indices].type))));

    if (fixed && !is_face) {
      // Fixed-size records: the size check above covers them all.
      if (is_vertex) {
        std::size_t offset[3];
        for (int a = 0; a < 3; ++a) {
          offset[a] = 0;
          for (int i = 0; i < layout.xyz[a]; ++i) offset[a] += sizeOf(e.properties[i].type);
        }
        const Type tx = e.properties[layout.xyz[0]].type, ty = e.properties[layout.xyz[1]].type,
                   tz = e.properties[layout.xyz[2]].type;
        for (std::uint64_t r = 0; r < e.count; ++r, pos += min_record) {
          const unsigned char* rec = data + pos;
          builder.addVertex(load<double>(tx, rec + offset[0], big),
                            load<double>(ty, rec + offset[1], big),
                            load<double>(tz, rec + offset[2], big), Where::byte(pos));
        }
      } else {
        pos += e.count * min_record;
      }
      continue;
    }

    for (std::uint64_t r = 0; r < e.count; ++r) {
      const std::size_t record_start = pos;
      double xyz[3] = {0, 0, 0};
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const Property& p = e.properties[i];
        if (!p.is_list) {
          const std::size_t s = sizeOf(p.type);
          if (bytes.size() - pos < s)
            builder.fail(ErrorCode::kInvalidInput, Where::byte(pos),
                         "truncated in '" + e.name + "' record " + std::to_string(r));
          if (is_vertex)
            for (int a = 0; a < 3; ++a)
              if (layout.xyz[a] == static_cast<int>(i))
                xyz[a] = load<double>(p.type, data + pos, big);
          pos += s;
          continue;
        }
        const std::size_t cs = sizeOf(p.count_type), is = sizeOf(p.type);
        if (bytes.size() - pos < cs)
          builder.fail(ErrorCode::kInvalidInput, Where::byte(pos),
                       "truncated in '" + e.name + "' record " + std::to_string(r));
        const std::int64_t n = load<std::int64_t>(p.count_type, data + pos, big);
        if (n < 0)
          builder.fail(
              ErrorCode::kInvalidInput, Where::byte(pos),
              "'" + e.name + "' record " + std::to_string(r) + " has a negative list length");
        pos += cs;
        if (static_cast<std::uint64_t>(n) > (bytes.size() - pos) / is)
          builder.fail(ErrorCode::kInvalidInput, Where::byte(pos),
                       "truncated: '" + e.name + "' record " + std::to_string(r) + " lists " +
                           std::to_string(n) + " items past the end of the input");
        if (is_face && layout.indices == static_cast<int>(i)) {
          polygon.resize(static_cast<std::size_t>(n));
          for (std::int64_t k = 0; k < n; ++k)
            polygon[k] = load<std::int64_t>(p.type, data + pos + k * is, big);
          builder.addPolygon(polygon.data(), polygon.size(), r, nv, Where::byte(record_start));
        }
        pos += static_cast<std::size_t>(n) * is;
      }
      if (is_vertex) builder.addVertex(xyz[0], xyz[1], xyz[2], Where::byte(record_start));
    }
  }
  if (pos != bytes.size())
    builder.fail(
        ErrorCode::kInvalidInput, Where::byte(pos),
        std::to_string(bytes.size() - pos) + " bytes of trailing data after the last element");
}

void readAscii(std::string_view bytes, const Header& h, const Layout& layout,
               MeshBuilder& builder) {
  AsciiTokens tokens(bytes.substr(h.data_offset), h.data_line);
  const std::uint64_t nv = layout.vertex->count;
  std::vector<std::int64_t> polygon;

  auto fetch = [&](const Element& e, std::uint64_t r) {
    std::string_view t = tokens.next();
    if (t.empty())
      builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()),
                   "truncated in '" + e.name + "' record " + std::to_string(r));
    return t;
  };
  auto integer = [&](const Element& e, std::uint64_t r, Type type) {
    std::string_view t = fetch(e, r);
    std::int64_t v = 0;
    if (!parseInt(t, v) || !inRange(type, v))
      builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()),
                   "'" + e.name + "' record " + std::to_string(r) + ": " + quoted(t) +
                       " is not a valid integer of its type");
    return v;
  };
  auto real = [&](const Element& e, std::uint64_t r, Type type) {
    if (isInteger(type)) return static_cast<double>(integer(e, r, type));
    std::string_view t = fetch(e, r);
    double v = 0;
    if (!parseDouble(t, v))
      builder.fail(
          ErrorCode::kInvalidInput, Where::line(tokens.line()),
          "'" + e.name + "' record " + std::to_string(r) + ": " + quoted(t) + " is not a number");
    return v;
  };

  for (const Element& e : h.elements) {
    const bool is_vertex = &e == layout.vertex, is_face = &e == layout.face;
    if (e.properties.empty()) continue;
    const std::uint64_t limit = is_vertex ? builder.limits().max_vertices
                                : is_face ? builder.limits().max_faces
                                          : UINT64_MAX;
    // Every value takes at least two bytes ("0 "); +1: the last may end the input.
    checkDeclaredCount(kFormat, Where::line(tokens.line()), "'" + e.name + "' records", e.count,
                       limit, tokens.remaining() + 1, 2 * e.properties.size());
    if (is_vertex) builder.reserve(e.count, 0);
    // A face record holding a triangle takes at least 8 bytes ("3 0 1 2\n").
    if (is_face) builder.reserve(0, std::min<std::uint64_t>(e.count, tokens.remaining() / 8));
    for (std::uint64_t r = 0; r < e.count; ++r) {
      double xyz[3] = {0, 0, 0};
      std::uint64_t record_line = 0;
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const Property& p = e.properties[i];
        if (!p.is_list) {
          if (is_vertex) {
            double v = real(e, r, p.type);
            if (record_line == 0) record_line = tokens.line();
            for (int a = 0; a < 3; ++a)
              if (layout.xyz[a] == static_cast<int>(i)) xyz[a] = v;
          } else {
            real(e, r, p.type);
          }
          continue;
        }
        const std::int64_t n = integer(e, r, p.count_type);
        if (n < 0)
          builder.fail(
              ErrorCode::kInvalidInput, Where::line(tokens.line()),
              "'" + e.name + "' record " + std::to_string(r) + " has a negative list length");
        if (static_cast<std::uint64_t>(n) > tokens.remaining() / 2 + 1)
          builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()),
                       "truncated: '" + e.name + "' record " + std::to_string(r) + " lists " +
                           std::to_string(n) + " items past the end of the input");
        const bool wanted = is_face && layout.indices == static_cast<int>(i);
        const std::uint64_t line = tokens.line();
        if (wanted) polygon.resize(static_cast<std::size_t>(n));
        for (std::int64_t k = 0; k < n; ++k) {
          if (isInteger(p.type)) {
            std::int64_t v = integer(e, r, p.type);
            if (wanted) polygon[k] = v;
          } else {
            real(e, r, p.type);
          }
        }
        if (wanted) builder.addPolygon(polygon.data(), polygon.size(), r, nv, Where::line(line));
      }
      if (is_vertex) builder.addVertex(xyz[0], xyz[1], xyz[2], Where::line(record_line));
    }
  }
  std::string_view t = tokens.next();
  if (!t.empty())
    builder.fail(ErrorCode::kInvalidInput, Where::line(tokens.line()),
                 "unexpected " + quoted(t) + " after the last element");
}

}  // namespace

ReadResult readPly(std::string_view bytes, const ReadLimits& limits) {
  MeshBuilder builder(kFormat, limits);
  const Header header = parseHeader(bytes, builder);
  const Layout layout = findLayout(header, builder);
  if (header.encoding == Encoding::kAscii)
    readAscii(bytes, header, layout, builder);
  else
    readBinary(bytes, header, layout, builder);
  return builder.finish(MeshFormat::kPly);
}

std::string writePly(const Mesh& mesh) {
  std::string out;
  out += "ply\nformat binary_little_endian 1.0\ncomment heatgeo\nelement vertex ";
  appendUint(out, mesh.vertices.size());
  out += "\nproperty double x\nproperty double y\nproperty double z\nelement face ";
  appendUint(out, mesh.faces.size());
  out += "\nproperty list uchar uint vertex_indices\nend_header\n";
  out.reserve(out.size() + mesh.vertices.size() * 24 + mesh.faces.size() * 13);
  for (const Vec3& v : mesh.vertices)
    for (double c : v) storeLE(out, c);
  for (const Triangle& f : mesh.faces) {
    out += '\x03';
    for (std::uint32_t i : f) storeLE(out, i);
  }
  return out;
}

}  // namespace heatgeo::core::detail
