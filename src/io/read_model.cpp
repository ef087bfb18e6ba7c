// Picks the reader by extension.
#include <cutcell/error.hpp>
#include <cutcell/io.hpp>

#include <algorithm>
#include <filesystem>

namespace cutcell::io {
namespace {

std::string lowercase_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace

std::vector<TriangleSoup> read_model(const std::string& path, const WarningSink& warn) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(ErrorKind::BadInput, path + ": is a folder, not a model file");
  const std::string ext = lowercase_extension(path);
  if (ext == ".stl") return read_stl(path, warn);
  if (ext == ".off") return {parse_polygon_file(read_file(path), path, PolygonFormat::off, warn)};
  if (ext == ".obj") return {parse_polygon_file(read_file(path), path, PolygonFormat::obj, warn)};
  if (ext == ".ply") return {parse_polygon_file(read_file(path), path, PolygonFormat::ply, warn)};
  if (ext.empty()) fail(ErrorKind::BadInput, path + ": no file extension to tell the format (use .stl, .off, .obj or .ply)");
  fail(ErrorKind::BadInput, path + ": unknown model format '" + ext + "' (use .stl, .off, .obj or .ply)");
}

std::vector<WeldedSolid> read_welded_model(const std::string& path, const WarningSink& warn) {
  const std::string ext = lowercase_extension(path);
  if (ext == ".stl")
    if (auto mesh = weld_binary_stl(path, warn)) return std::vector<WeldedSolid>{{"", std::move(*mesh)}};
  std::vector<WeldedSolid> solids;
  for (const auto& soup : read_model(path, warn)) solids.push_back({soup.name, weld(soup, warn)});
  return solids;
}

}  // namespace cutcell::io
