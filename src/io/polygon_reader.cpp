// Our own OFF, OBJ and PLY readers. CGAL 5.5's readers were fuzzed here (test/fuzz/fuzz_polygon.cpp)
// and fail on malformed files within seconds: a PLY `property` line before any `element` is
// undefined behaviour (PLY_reader::init calls back() on an empty vector), and an OFF face count
// such as 3333333333333300 is allocated before it is read. So these formats are read here, with
// every count bounded by the bytes left before anything is allocated; the oracle tests check that
// they read the libcgal-demo meshes exactly as CGAL does.
#include "io/text.hpp"

#include <cutcell/error.hpp>
#include <cutcell/io.hpp>

#include <algorithm>
#include <bit>
#include <cstring>

namespace cutcell::io {
namespace {

// Polygons as read: corner indices into `points`, resolved and fanned only when the file is done
// (OBJ and PLY may give faces before all vertices).
struct PolygonSoup {
  std::vector<Vec3> points;
  std::vector<std::uint64_t> corners;  // indices, polygon after polygon
  std::vector<std::uint64_t> first;    // polygon p is corners[first[p] .. first[p+1])
  std::vector<std::size_t> line;       // where polygon p was read, for messages (0 for binary)
  PolygonSoup() { first.push_back(0); }
  void end_polygon(std::size_t at_line) {
    first.push_back(corners.size());
    line.push_back(at_line);
  }
  std::size_t polygons() const { return line.size(); }
};

std::string where(const std::string& source, std::size_t line) {
  return line ? source + ":" + std::to_string(line) : source;
}

// Calls triangle(i, j, k), indices into in.points (checked), for each polygon fanned from its
// first corner, polygon after polygon: the facets, numbered in that order.
template <class Triangle>
void fan(const PolygonSoup& in, const std::string& source, Triangle&& triangle) {
  if (in.polygons() == 0) fail(ErrorKind::BadInput, source + ": no faces (a point cloud is not a solid)");
  for (std::size_t p = 0; p < in.polygons(); ++p) {
    const auto b = in.first[p], e = in.first[p + 1];
    for (auto c = b; c < e; ++c)
      if (in.corners[c] >= in.points.size())
        fail(ErrorKind::BadInput, where(source, in.line[p]) + ": face " + std::to_string(p + 1) + " refers to vertex " +
                                      std::to_string(in.corners[c] + 1) + " of " + std::to_string(in.points.size()));
    for (auto c = b + 1; c + 1 < e; ++c) triangle(in.corners[b], in.corners[c], in.corners[c + 1]);
  }
}

std::size_t fanned_triangles(const PolygonSoup& in) { return in.corners.size() - 2 * in.polygons(); }

// `at()` names the place: built only for the message (a string a face was a tenth of reading an OFF file).
template <class Where>
void check_corner_count(std::uint64_t n, const Where& at, std::size_t face) {
  if (n < 3) fail(ErrorKind::BadInput, at() + ": face " + std::to_string(face) + " has " + std::to_string(n) + " corners (at least 3)");
}

// ---- OFF ------------------------------------------------------------------------------------------

PolygonSoup parse_off(const std::string& bytes, const std::string& source) {
  LineScanner lines(bytes, source, '#');
  Line header = lines.next_nonblank();
  const auto keyword = header.token();
  // [ST][C][N]OFF: texture, colour and normal data follow the coordinates and are ignored.
  const bool off = keyword.size() >= 3 && keyword.substr(keyword.size() - 3) == "OFF" &&
                   keyword.find_first_not_of("STCN") == keyword.size() - 3;
  if (!off) {
    if (keyword.ends_with("OFF")) header.error("'" + std::string(keyword) + "' files (homogeneous or n-dimensional) are not supported");
    header.error("not an OFF file (expected 'OFF', found " + shown(keyword) + ")");
  }
  if (!header.at_end() && header.peek() == "BINARY") header.error("binary OFF is not supported; write it as text");
  Line counts = header.at_end() ? lines.next_nonblank() : header;
  const auto nv = counts.count("vertex count"), nf = counts.count("face count");
  // The smallest vertex line is "0 0 0\n" (6 bytes), the smallest face line "3 0 0 0\n" (8).
  const std::uint64_t left = lines.bytes_left();
  if (nv > left / 6 || nf > left / 8 || nv * 6 + nf * 8 > left)
    counts.error(std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces cannot fit in the " +
                 std::to_string(left) + " bytes that follow (truncated file or wrong counts)");
  PolygonSoup soup;
  soup.points.reserve(nv);
  // Triangles mostly: a vector grown by doubling had touched twice the memory, each first touch slow.
  soup.corners.reserve(3 * nf);
  soup.first.reserve(nf + 1);
  soup.line.reserve(nf);
  for (std::uint64_t v = 0; v < nv; ++v) {
    Line l = lines.next_nonblank();
    soup.points.push_back({l.number(), l.number(), l.number()});
  }
  for (std::uint64_t f = 0; f < nf; ++f) {
    Line l = lines.next_nonblank();
    const auto n = l.count("corner count");
    check_corner_count(n, [&] { return where(source, l.number_of_line()); }, f + 1);
    for (std::uint64_t c = 0; c < n; ++c) {
      // Checked as the corners come, not by counting the line's tokens first (a second pass).
      if (l.at_end()) l.error("face " + std::to_string(f + 1) + " declares " + std::to_string(n) + " corners but the line has fewer");
      soup.corners.push_back(l.count("vertex index"));
    }
    soup.end_polygon(l.number_of_line());
  }
  return soup;
}

// ---- OBJ ------------------------------------------------------------------------------------------

// "i", "i/t", "i//n" or "i/t/n": the vertex index, negative counting back from the last vertex.
std::uint64_t obj_corner(Line& l, std::uint64_t vertices_so_far) {
  const auto t = l.token();
  const auto slash = t.find('/');
  std::int64_t i = 0;
  if (!parse_integer(t.substr(0, slash), i) || i == 0) l.error("bad face corner " + shown(t) + " (expected a vertex index, 1-based)");
  if (i > 0) return std::uint64_t(i - 1);
  if (std::uint64_t(-(i + 1)) >= vertices_so_far) l.error("face corner " + shown(t) + " counts back past the first vertex");
  return vertices_so_far - std::uint64_t(-i);
}

bool is_ignored_obj_statement(std::string_view keyword) {
  // Normals, texture coordinates, groups, smoothing, materials, lines and points carry no solid.
  static constexpr std::string_view ignored[] = {"vn", "vt", "vp", "g", "o", "s", "usemtl", "mtllib", "l", "p"};
  return std::find(std::begin(ignored), std::end(ignored), keyword) != std::end(ignored);
}

PolygonSoup parse_obj(const std::string& bytes, const std::string& source, const WarningSink& warn) {
  LineScanner lines(bytes, source, '#');
  PolygonSoup soup;
  std::size_t unsupported = 0, first_unsupported = 0;
  std::string first_keyword;
  while (!lines.at_end()) {
    Line l = lines.next();
    if (l.at_end()) continue;
    const auto keyword = l.token();
    if (keyword == "v") {
      soup.points.push_back({l.number(), l.number(), l.number()});  // a w or a colour may follow
    } else if (keyword == "f") {
      const auto n = l.tokens_left();
      check_corner_count(n, [&] { return where(source, l.number_of_line()); }, soup.polygons() + 1);
      for (std::size_t c = 0; c < n; ++c) soup.corners.push_back(obj_corner(l, soup.points.size()));
      soup.end_polygon(l.number_of_line());
    } else if (!is_ignored_obj_statement(keyword)) {
      if (unsupported++ == 0) {
        first_unsupported = l.number_of_line();
        first_keyword = std::string(keyword.substr(0, 40));
      }
    }
  }
  if (unsupported && warn)
    warn(source + ": ignored " + std::to_string(unsupported) + " lines with unsupported OBJ statements (first: line " +
         std::to_string(first_unsupported) + ", '" + first_keyword + "')");
  if (soup.points.empty()) fail(ErrorKind::BadInput, source + ": no vertices ('v' lines); not an OBJ file?");
  return soup;
}

// ---- PLY ------------------------------------------------------------------------------------------

enum class PlyType : std::uint8_t { i8, u8, i16, u16, i32, u32, f32, f64 };

std::size_t size_of(PlyType t) {
  static constexpr std::size_t sizes[] = {1, 1, 2, 2, 4, 4, 4, 8};
  return sizes[int(t)];
}

bool parse_ply_type(std::string_view s, PlyType& t) {
  static constexpr std::pair<std::string_view, PlyType> names[] = {
      {"char", PlyType::i8},   {"int8", PlyType::i8},     {"uchar", PlyType::u8},   {"uint8", PlyType::u8},
      {"short", PlyType::i16}, {"int16", PlyType::i16},   {"ushort", PlyType::u16}, {"uint16", PlyType::u16},
      {"int", PlyType::i32},   {"int32", PlyType::i32},   {"uint", PlyType::u32},   {"uint32", PlyType::u32},
      {"float", PlyType::f32}, {"float32", PlyType::f32}, {"double", PlyType::f64}, {"float64", PlyType::f64}};
  for (const auto& [name, type] : names)
    if (s == name) {
      t = type;
      return true;
    }
  return false;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::f32;
  bool list = false;
  PlyType count_type = PlyType::u8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  std::size_t line = 0;
  // Fewest bytes one element takes in the body: a bound on `count` before anything is read.
  std::uint64_t min_bytes(bool ascii) const {
    std::uint64_t b = 0;
    for (const auto& p : properties) b += ascii ? 2 : size_of(p.list ? p.count_type : p.type);
    return b;
  }
};

enum class PlyFormat { ascii, little, big };

struct PlyHeader {
  PlyFormat format = PlyFormat::ascii;
  std::vector<PlyElement> elements;
  std::size_t body = 0;  // byte offset of the first element
  std::size_t body_line = 0;
};

PlyHeader parse_ply_header(const std::string& bytes, const std::string& source) {
  LineScanner lines(bytes, source, '\0');
  PlyHeader h;
  if (lines.next().token() != "ply") fail(ErrorKind::BadInput, source + ": not a PLY file (the first line is not 'ply')");
  Line f = lines.next();
  if (f.token() != "format") f.error("expected 'format' on the second line");
  const auto kind = f.token();
  if (kind == "ascii") h.format = PlyFormat::ascii;
  else if (kind == "binary_little_endian") h.format = PlyFormat::little;
  else if (kind == "binary_big_endian") h.format = PlyFormat::big;
  else f.error("unknown PLY format " + shown(kind) + " (ascii, binary_little_endian or binary_big_endian)");
  for (;;) {
    if (lines.at_end()) fail(ErrorKind::BadInput, source + ": PLY header has no 'end_header' line");
    Line l = lines.next();
    const auto keyword = l.token();
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") break;
    if (keyword == "element") {
      PlyElement e;
      e.name = std::string(l.token());
      e.count = l.count("element count");
      e.line = l.number_of_line();
      h.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (h.elements.empty()) l.error("'property' before any 'element'");
      PlyProperty p;
      auto type = l.token();
      if (type == "list") {
        p.list = true;
        if (!parse_ply_type(l.token(), p.count_type) || p.count_type == PlyType::f32 || p.count_type == PlyType::f64)
          l.error("a list's count type must be an integer type");
        type = l.token();
      }
      if (!parse_ply_type(type, p.type)) l.error("unknown property type " + shown(type));
      p.name = std::string(l.token());
      if (p.name.empty()) l.error("property without a name");
      h.elements.back().properties.push_back(std::move(p));
    } else {
      l.error("unknown PLY header line " + shown(keyword));
    }
  }
  h.body = lines.offset();
  h.body_line = lines.line();
  const bool ascii = h.format == PlyFormat::ascii;
  std::uint64_t need = 0;
  for (const auto& e : h.elements) {
    const auto b = e.min_bytes(ascii);
    // Bounded one by one so that no product or sum can wrap; ASCII may lack a final newline.
    if (b && (e.count > (bytes.size() + 1) / b || (need += e.count * b) > bytes.size() - h.body + 1))
      fail(ErrorKind::BadInput, where(source, e.line) + ": " + std::to_string(e.count) + " '" + e.name +
                                    "' elements cannot fit in the file (truncated file or wrong count)");
  }
  return h;
}

// The values of a PLY body, text or binary, read one at a time.
class PlyValues {
 public:
  PlyValues(const std::string& bytes, const std::string& source, const PlyHeader& h)
      : bytes_(bytes), source_(source), format_(h.format), pos_(h.body),
        text_(h.format == PlyFormat::ascii ? std::string_view(bytes).substr(h.body) : std::string_view(), source, h.body_line) {}

  double scalar(PlyType t, const char* what) {
    if (format_ == PlyFormat::ascii) {
      const double v = text_.number();
      if (t != PlyType::f32 && t != PlyType::f64 && v != std::floor(v)) text_.error(std::string(what) + " must be an integer");
      return v;
    }
    const auto n = size_of(t);
    if (pos_ + n > bytes_.size()) fail(ErrorKind::BadInput, source_ + ": binary PLY body ends early (truncated file)");
    unsigned char b[8];
    std::memcpy(b, bytes_.data() + pos_, n);
    pos_ += n;
    if ((format_ == PlyFormat::big) == (std::endian::native == std::endian::little)) std::reverse(b, b + n);
    return decode(t, b);
  }
  std::uint64_t index(PlyType t, const char* what) {
    const double v = scalar(t, what);
    if (!(v >= 0) || v >= 18446744073709551616.0) fail(ErrorKind::BadInput, position() + ": negative or huge " + std::string(what));
    return std::uint64_t(v);
  }
  std::uint64_t bytes_left() const { return format_ == PlyFormat::ascii ? text_.bytes_left() : bytes_.size() - pos_; }
  std::string position() const { return format_ == PlyFormat::ascii ? text_.position() : source_ + " (byte " + std::to_string(pos_) + ")"; }

 private:
  static double decode(PlyType t, const unsigned char* b) {
    switch (t) {
      case PlyType::i8: return double(std::int8_t(b[0]));
      case PlyType::u8: return double(b[0]);
      case PlyType::i16: return double(load<std::int16_t>(b));
      case PlyType::u16: return double(load<std::uint16_t>(b));
      case PlyType::i32: return double(load<std::int32_t>(b));
      case PlyType::u32: return double(load<std::uint32_t>(b));
      case PlyType::f32: return double(load<float>(b));
      case PlyType::f64: return load<double>(b);
    }
    return 0;
  }
  template <class T>
  static T load(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return v;
  }
  const std::string& bytes_;
  const std::string& source_;
  PlyFormat format_;
  std::size_t pos_;
  TokenStream text_;
};

int property_index(const PlyElement& e, std::initializer_list<std::string_view> names, bool list) {
  for (std::size_t i = 0; i < e.properties.size(); ++i)
    if (e.properties[i].list == list && std::find(names.begin(), names.end(), e.properties[i].name) != names.end()) return int(i);
  return -1;
}

void read_vertices(PlyValues& in, const PlyElement& e, PolygonSoup& soup, const std::string& source) {
  const int ix = property_index(e, {"x"}, false), iy = property_index(e, {"y"}, false), iz = property_index(e, {"z"}, false);
  if (ix < 0 || iy < 0 || iz < 0) fail(ErrorKind::BadInput, where(source, e.line) + ": 'vertex' element without x, y and z properties");
  soup.points.reserve(soup.points.size() + e.count);
  for (std::uint64_t v = 0; v < e.count; ++v) {
    Vec3 p{};
    for (int i = 0; i < int(e.properties.size()); ++i) {
      const auto& prop = e.properties[i];
      if (prop.list) {
        for (auto n = in.index(prop.count_type, "list count"); n > 0; --n) in.scalar(prop.type, "list entry");
        continue;
      }
      const double x = in.scalar(prop.type, prop.name.c_str());
      if (i == ix) p[0] = x;
      if (i == iy) p[1] = x;
      if (i == iz) p[2] = x;
    }
    for (double x : p)
      if (!std::isfinite(x)) fail(ErrorKind::BadInput, in.position() + ": vertex " + std::to_string(v + 1) + " has a non-finite coordinate");
    soup.points.push_back(p);
  }
}

void read_faces(PlyValues& in, const PlyElement& e, PolygonSoup& soup, const std::string& source) {
  const int iv = property_index(e, {"vertex_indices", "vertex_index"}, true);
  if (iv < 0) fail(ErrorKind::BadInput, where(source, e.line) + ": 'face' element without a 'vertex_indices' list");
  for (std::uint64_t f = 0; f < e.count; ++f) {
    for (int i = 0; i < int(e.properties.size()); ++i) {
      const auto& prop = e.properties[i];
      if (!prop.list) {
        in.scalar(prop.type, prop.name.c_str());
        continue;
      }
      const auto n = in.index(prop.count_type, "list count");
      if (i == iv) check_corner_count(n, [&] { return in.position(); }, soup.polygons() + 1);
      // Each entry takes a byte or more: a count the body cannot hold is refused before the loop.
      if (n > in.bytes_left()) fail(ErrorKind::BadInput, in.position() + ": list of " + std::to_string(n) + " entries runs past the end of the file");
      for (std::uint64_t c = 0; c < n; ++c) {
        const auto idx = in.index(prop.type, "vertex index");
        if (i == iv) soup.corners.push_back(idx);
      }
      if (i == iv) soup.end_polygon(0);
    }
  }
}

void skip_element(PlyValues& in, const PlyElement& e) {
  for (std::uint64_t k = 0; k < e.count; ++k)
    for (const auto& prop : e.properties) {
      if (!prop.list) {
        in.scalar(prop.type, prop.name.c_str());
        continue;
      }
      const auto n = in.index(prop.count_type, "list count");
      if (n > in.bytes_left()) fail(ErrorKind::BadInput, in.position() + ": list of " + std::to_string(n) + " entries runs past the end of the file");
      for (std::uint64_t c = 0; c < n; ++c) in.scalar(prop.type, "list entry");
    }
}

PolygonSoup parse_ply(const std::string& bytes, const std::string& source) {
  const PlyHeader h = parse_ply_header(bytes, source);
  PlyValues in(bytes, source, h);
  PolygonSoup soup;
  bool have_vertices = false;
  for (const auto& e : h.elements) {
    if (e.properties.empty()) continue;  // nothing to read
    if (e.name == "vertex" && !have_vertices) {
      read_vertices(in, e, soup, source);
      have_vertices = true;
    } else if (e.name == "face") {
      read_faces(in, e, soup, source);
    } else {
      skip_element(in, e);
    }
  }
  if (!have_vertices) fail(ErrorKind::BadInput, source + ": PLY file without a 'vertex' element");
  return soup;
}

PolygonSoup parse_polygons(const std::string& bytes, const std::string& source, PolygonFormat format, const WarningSink& warn) {
  switch (format) {
    case PolygonFormat::off: return parse_off(bytes, source);
    case PolygonFormat::obj: return parse_obj(bytes, source, warn);
    case PolygonFormat::ply: return parse_ply(bytes, source);
  }
  fail(ErrorKind::Internal, "unknown polygon format");
}

}  // namespace

TriangleSoup parse_polygon_file(const std::string& bytes, const std::string& source, PolygonFormat format,
                                const WarningSink& warn) {
  const PolygonSoup polygons = parse_polygons(bytes, source, format, warn);
  TriangleSoup soup;
  soup.source = source;
  soup.corners.reserve(3 * fanned_triangles(polygons));
  const auto& p = polygons.points;
  fan(polygons, source, [&](std::uint64_t a, std::uint64_t b, std::uint64_t c) { soup.corners.insert(soup.corners.end(), {p[a], p[b], p[c]}); });
  return soup;
}

TriangleMesh parse_polygon_mesh(const std::string& bytes, const std::string& source, PolygonFormat format, const WarningSink& warn) {
  const PolygonSoup polygons = parse_polygons(bytes, source, format, warn);
  Welder welder(source, fanned_triangles(polygons));
  welder.list_points(polygons.points);
  fan(polygons, source, [&](std::uint64_t a, std::uint64_t b, std::uint64_t c) { welder.add_facet_of(a, b, c); });
  return std::move(welder).finish(warn);
}

}  // namespace cutcell::io
