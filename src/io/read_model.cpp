// Picks the reader by extension.
#include <cutcell/error.hpp>
#include <cutcell/io.hpp>

#include <algorithm>
#include <filesystem>

namespace cutcell::io {
namespace {

enum class Format { stl, off, obj, ply };

Format format_of(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(ErrorKind::BadInput, path + ": is a folder, not a model file");
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".stl") return Format::stl;
  if (ext == ".off") return Format::off;
  if (ext == ".obj") return Format::obj;
  if (ext == ".ply") return Format::ply;
  if (ext.empty()) fail(ErrorKind::BadInput, path + ": no file extension to tell the format (use .stl, .off, .obj or .ply)");
  fail(ErrorKind::BadInput, path + ": unknown model format '" + ext + "' (use .stl, .off, .obj or .ply)");
}

PolygonFormat polygon_format(Format f) { return f == Format::off ? PolygonFormat::off : f == Format::obj ? PolygonFormat::obj : PolygonFormat::ply; }

}  // namespace

std::vector<TriangleSoup> read_model(const std::string& path, const WarningSink& warn) {
  const Format format = format_of(path);
  if (format == Format::stl) return read_stl(path, warn);
  return {parse_polygon_file(read_file(path), path, polygon_format(format), warn)};
}

std::vector<WeldedSolid> read_welded_model(const std::string& path, const WarningSink& warn) {
  const Format format = format_of(path);
  if (format != Format::stl) return std::vector<WeldedSolid>{{"", parse_polygon_mesh(read_file(path), path, polygon_format(format), warn)}};
  if (auto mesh = weld_binary_stl(path, warn)) return std::vector<WeldedSolid>{{"", std::move(*mesh)}};
  std::vector<WeldedSolid> solids;
  for (const auto& soup : read_stl(path, warn)) solids.push_back({soup.name, weld(soup, warn)});
  return solids;
}

}  // namespace cutcell::io
