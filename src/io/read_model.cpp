// Picks the reader by extension.
#include <cutcell/error.hpp>
#include <cutcell/io.hpp>

#include <algorithm>
#include <filesystem>

namespace cutcell::io {

std::vector<TriangleSoup> read_model(const std::string& path, const WarningSink& warn) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(ErrorKind::BadInput, path + ": is a folder, not a model file");
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".stl") return read_stl(path, warn);
  if (ext == ".off") return {parse_polygon_file(read_file(path), path, PolygonFormat::off, warn)};
  if (ext == ".obj") return {parse_polygon_file(read_file(path), path, PolygonFormat::obj, warn)};
  if (ext == ".ply") return {parse_polygon_file(read_file(path), path, PolygonFormat::ply, warn)};
  if (ext.empty()) fail(ErrorKind::BadInput, path + ": no file extension to tell the format (use .stl, .off, .obj or .ply)");
  fail(ErrorKind::BadInput, path + ": unknown model format '" + ext + "' (use .stl, .off, .obj or .ply)");
}

}  // namespace cutcell::io
