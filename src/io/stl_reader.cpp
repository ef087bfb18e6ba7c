// Our own STL reader. CGAL 5.5's reader accepts malformed files (NaN coordinates, ASCII text in a
// binary header, short facet counts), so STL is read here and checked strictly.
#include "io/text.hpp"

#include <cutcell/error.hpp>
#include <cutcell/io.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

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

// Corner c (0..2) of the binary facet record at `rec` (50 bytes; its 12 bytes of stored normal are
// skipped: orientation comes from the winding), checked finite.
Vec3 binary_corner(const char* rec, int c, const std::string& source, std::uint64_t facet) {
  const char* p = rec + 12 + 12 * c;
  // -0.0 becomes +0.0; the point built whole (see welded_position)
  const Vec3 v{double(read_f32_le(p)) + 0.0, double(read_f32_le(p + 4)) + 0.0, double(read_f32_le(p + 8)) + 0.0};
  check_finite(v, source, facet);
  return v;
}

TriangleSoup parse_binary(const std::string& bytes, const std::string& source, std::uint64_t count) {
  TriangleSoup soup;
  soup.source = source;
  soup.corners.reserve(count * 3);
  for (std::uint64_t f = 0; f < count; ++f)
    for (int c = 0; c < 3; ++c) soup.corners.push_back(binary_corner(bytes.data() + 84 + 50 * f, c, source, f + 1));
  return soup;
}

void expect(TokenStream& cur, std::string_view keyword) {
  const auto t = cur.token();
  if (!iequals(t, keyword)) cur.error("expected '" + std::string(keyword) + "', found " + shown(t));
}

std::vector<TriangleSoup> parse_ascii(const std::string& text, const std::string& source,
                                      const WarningSink& warn) {
  TokenStream cur(text, source);
  std::vector<TriangleSoup> solids;
  std::size_t facet_number = 0;
  while (!cur.at_end()) {
    if (cur.only_padding_left()) {
      // Some exporters pad the file with NUL bytes after the last endsolid.
      if (warn) warn(source + ": ignored NUL bytes after the last 'endsolid'");
      break;
    }
    expect(cur, "solid");
    TriangleSoup soup;
    soup.source = source;
    soup.name = cur.rest_of_line();
    while (!soup.name.empty() && std::isspace(static_cast<unsigned char>(soup.name.back()))) soup.name.pop_back();
    bool closed = false;
    while (!cur.at_end()) {
      auto t = cur.token();
      if (iequals(t, "endsolid")) {
        cur.rest_of_line();
        closed = true;
        break;
      }
      if (!iequals(t, "facet")) cur.error("expected 'facet' or 'endsolid', found '" + std::string(t.substr(0, 40)) + "'");
      ++facet_number;
      expect(cur, "normal");
      for (int i = 0; i < 3; ++i) cur.number();  // stored normal ignored: winding decides
      expect(cur, "outer");
      expect(cur, "loop");
      for (int c = 0; c < 3; ++c) {
        expect(cur, "vertex");
        Vec3 v;
        for (double& x : v)
          if (auto why = number_problem(cur.token(), x); !why.empty()) cur.error("facet " + std::to_string(facet_number) + ": " + why);
        soup.corners.push_back(v);
      }
      auto end = cur.token();
      if (iequals(end, "vertex"))
        cur.error("facet " + std::to_string(facet_number) + " has more than three vertices; triangulate it");
      if (!iequals(end, "endloop")) cur.error("expected 'endloop', found '" + std::string(end.substr(0, 40)) + "'");
      expect(cur, "endfacet");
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
  return bytes.size() >= p + 5 && iequals(std::string_view(bytes).substr(p, 5), "solid");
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

std::optional<TriangleMesh> weld_binary_stl(const std::string& path, const WarningSink& warn) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  if (ec || size < 84 + 50) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  char head[84];
  if (!in.read(head, sizeof head)) return std::nullopt;
  const std::uint64_t count = read_u32_le(head + 80);
  if (size != 84 + 50 * count) return std::nullopt;
  Welder welder(path, count);
  constexpr std::uint64_t kBlock = 1310;  // facets: 64 KiB
  std::vector<char> block(50 * kBlock);
  for (std::uint64_t f = 0; f < count;) {
    const std::uint64_t n = std::min(kBlock, count - f);
    if (!in.read(block.data(), std::streamsize(50 * n))) return std::nullopt;  // shorter than it was
    for (std::uint64_t k = 0; k < n; ++k, ++f) {
      const char* rec = block.data() + 50 * k;
      welder.add_facet(binary_corner(rec, 0, path, f + 1), binary_corner(rec, 1, path, f + 1), binary_corner(rec, 2, path, f + 1));
    }
  }
  if (in.peek() != std::ifstream::traits_type::eof()) return std::nullopt;  // grew while it was read
  return std::move(welder).finish(warn);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(ErrorKind::BadInput, path + ": cannot open file");
  // Large reads straight into the string (a stringstream copy took 20-40 ms for a 2.5 MB STL);
  // the size is a hint only, so pipes and files that grow are read to their end as well.
  std::error_code ec;
  const auto hint = std::filesystem::file_size(path, ec);
  std::string data(ec ? std::size_t(1) << 20 : std::size_t(hint) + 1, '\0');
  std::size_t used = 0;
  for (;;) {
    in.read(data.data() + used, std::streamsize(data.size() - used));
    used += std::size_t(in.gcount());
    if (!in) break;
    data.resize(2 * data.size());
  }
  if (in.bad()) fail(ErrorKind::BadInput, path + ": read error");
  data.resize(used);
  return data;
}

}  // namespace cutcell::io
