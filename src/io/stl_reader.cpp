// Our own STL reader. CGAL 5.5's reader accepts malformed files (NaN coordinates, ASCII text in a
// binary header, short facet counts), so STL is read here and checked strictly.
#include <cutcell/error.hpp>
#include <cutcell/io.hpp>

#include <algorithm>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>

namespace cutcell::io {
namespace {

std::uint32_t read_u32_le(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 |
         std::uint32_t(b[3]) << 24;
}

float read_f32_le(const char* p) {
  std::uint32_t u = read_u32_le(p);
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

void check_finite(const Vec3& v, const std::string& source, std::size_t facet) {
  for (double x : v)
    if (!std::isfinite(x))
      fail(ErrorKind::BadInput, source + ": facet " + std::to_string(facet) +
                                    " has a non-finite coordinate (NaN or Inf); fix the export");
}

TriangleSoup parse_binary(const std::string& bytes, const std::string& source, std::uint64_t count) {
  TriangleSoup soup;
  soup.source = source;
  soup.corners.reserve(count * 3);
  for (std::uint64_t f = 0; f < count; ++f) {
    const char* rec = bytes.data() + 84 + 50 * f;
    for (int c = 0; c < 3; ++c) {
      // 12 bytes of stored normal are skipped: orientation comes from the winding.
      const char* p = rec + 12 + 12 * c;
      Vec3 v{read_f32_le(p), read_f32_le(p + 4), read_f32_le(p + 8)};
      check_finite(v, source, f + 1);
      for (double& x : v) x += 0.0;  // -0.0 becomes +0.0
      soup.corners.push_back(v);
    }
  }
  return soup;
}

// Tokenizer for ASCII STL that tracks line numbers for messages.
class AsciiCursor {
 public:
  AsciiCursor(const std::string& text, std::string source) : s_(text), source_(std::move(source)) {
    if (s_.size() >= 3 && s_.compare(0, 3, "\xEF\xBB\xBF") == 0) pos_ = 3;  // UTF-8 BOM
  }
  bool at_end() {
    skip_space();
    return pos_ >= s_.size();
  }
  std::string_view token() {
    skip_space();
    std::size_t b = pos_;
    while (pos_ < s_.size() && !is_space(s_[pos_])) ++pos_;
    return std::string_view(s_).substr(b, pos_ - b);
  }
  std::string rest_of_line() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t')) ++pos_;
    std::size_t b = pos_;
    while (pos_ < s_.size() && s_[pos_] != '\n' && s_[pos_] != '\r') ++pos_;
    return s_.substr(b, pos_ - b);
  }
  void expect(std::string_view keyword) {
    auto t = token();
    if (!iequals(t, keyword)) error("expected '" + std::string(keyword) + "', found " + shown(t));
  }
  double number() {
    auto t = token();
    double v = 0;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec == std::errc::invalid_argument || p != t.data() + t.size())
      error("expected a number, found " + shown(t));
    if (ec == std::errc::result_out_of_range || !std::isfinite(v))
      error("number " + shown(t) + " is out of range or not finite");
    return v + 0.0;
  }
  [[noreturn]] void error(const std::string& what) const {
    const bool at_end = pos_ >= s_.size();
    fail(ErrorKind::BadInput, source_ + ":" + std::to_string(line_) + ": " + what + (at_end ? " at the end of the file (truncated?)" : ""));
  }
  static bool iequals(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
             return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
           });
  }
  std::size_t line() const { return line_; }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
  static std::string shown(std::string_view t) {
    if (t.empty()) return "end of file";
    return "'" + std::string(t.substr(0, 40)) + "'";
  }
  void skip_space() {
    while (pos_ < s_.size() && is_space(s_[pos_])) {
      if (s_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  const std::string& s_;
  std::string source_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

std::vector<TriangleSoup> parse_ascii(const std::string& text, const std::string& source,
                                      const WarningSink& warn) {
  AsciiCursor cur(text, source);
  std::vector<TriangleSoup> solids;
  std::size_t facet_number = 0;
  while (!cur.at_end()) {
    cur.expect("solid");
    TriangleSoup soup;
    soup.source = source;
    soup.name = cur.rest_of_line();
    while (!soup.name.empty() && std::isspace(static_cast<unsigned char>(soup.name.back()))) soup.name.pop_back();
    bool closed = false;
    while (!cur.at_end()) {
      auto t = cur.token();
      if (AsciiCursor::iequals(t, "endsolid")) {
        cur.rest_of_line();
        closed = true;
        break;
      }
      if (!AsciiCursor::iequals(t, "facet")) cur.error("expected 'facet' or 'endsolid', found '" + std::string(t.substr(0, 40)) + "'");
      ++facet_number;
      cur.expect("normal");
      for (int i = 0; i < 3; ++i) cur.number();  // stored normal ignored: winding decides
      cur.expect("outer");
      cur.expect("loop");
      for (int c = 0; c < 3; ++c) {
        cur.expect("vertex");
        Vec3 v{cur.number(), cur.number(), cur.number()};
        soup.corners.push_back(v);
      }
      auto end = cur.token();
      if (AsciiCursor::iequals(end, "vertex"))
        cur.error("facet " + std::to_string(facet_number) + " has more than three vertices; triangulate it");
      if (!AsciiCursor::iequals(end, "endloop")) cur.error("expected 'endloop', found '" + std::string(end.substr(0, 40)) + "'");
      cur.expect("endfacet");
    }
    if (!closed && warn) warn(source + ": missing 'endsolid' at end of file");
    if (soup.corners.empty()) cur.error("solid '" + soup.name + "' has no facets");
    solids.push_back(std::move(soup));
  }
  if (solids.empty()) fail(ErrorKind::BadInput, source + ": empty file, no facets");
  return solids;
}

bool looks_like_ascii(const std::string& bytes) {
  std::size_t p = bytes.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  while (p < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[p]))) ++p;
  return bytes.size() >= p + 5 && AsciiCursor::iequals(std::string_view(bytes).substr(p, 5), "solid");
}

}  // namespace

std::vector<TriangleSoup> parse_stl(const std::string& bytes, const std::string& source,
                                    const WarningSink& warn) {
  // Binary is decided by size alone (84 + 50*n in 64 bits), whatever the header says: binary
  // files from many exporters begin with "solid".
  if (bytes.size() >= 84) {
    std::uint64_t count = read_u32_le(bytes.data() + 80);
    if (std::uint64_t(bytes.size()) == 84 + 50 * count) {
      if (count == 0) fail(ErrorKind::BadInput, source + ": binary STL with zero facets");
      return {parse_binary(bytes, source, count)};
    }
  }
  if (looks_like_ascii(bytes)) return parse_ascii(bytes, source, warn);
  if (bytes.empty()) fail(ErrorKind::BadInput, source + ": empty file");
  std::string why = source + ": not an STL file: ";
  if (bytes.size() < 84)
    why += "only " + std::to_string(bytes.size()) + " bytes (a binary STL has at least 84) and no 'solid' keyword";
  else
    why += "size " + std::to_string(bytes.size()) + " bytes does not match the binary facet count " +
           std::to_string(read_u32_le(bytes.data() + 80)) + " (expects " +
           std::to_string(84 + 50 * std::uint64_t(read_u32_le(bytes.data() + 80))) +
           " bytes; truncated?) and it does not start with 'solid'";
  fail(ErrorKind::BadInput, why);
}

std::vector<TriangleSoup> read_stl(const std::string& path, const WarningSink& warn) {
  return parse_stl(read_file(path), path, warn);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(ErrorKind::BadInput, path + ": cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail(ErrorKind::BadInput, path + ": read error");
  return std::move(ss).str();
}

}  // namespace cutcell::io
