// Picks the reader by extension.
#include <cutcell/error.hpp>
#include <cutcell/io.hpp>

#include <algorithm>

namespace cutcell::io {

std::vector<TriangleSoup> read_model(const std::string& path, const WarningSink& warn) {
  auto dot = path.find_last_of('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == "stl") return read_stl(path, warn);
  if (ext == "off") return {parse_polygon_file(read_file(path), path, PolygonFormat::off, warn)};
  if (ext == "obj") return {parse_polygon_file(read_file(path), path, PolygonFormat::obj, warn)};
  if (ext == "ply") return {parse_polygon_file(read_file(path), path, PolygonFormat::ply, warn)};
  fail(ErrorKind::BadInput, path + ": unknown model format '." + ext + "' (use .stl, .off, .obj or .ply)");
}

}  // namespace cutcell::io
