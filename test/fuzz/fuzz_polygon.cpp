// libFuzzer target: the OFF/OBJ/PLY front end (CGAL's polygon soup readers behind ours). The first
// byte picks the format, the rest is the file. Invariant mode: an accepted file gives a non-empty
// soup of whole triangles with finite coordinates, and welding it gives indices in range.
#include <cutcell/error.hpp>
#include <cutcell/io.hpp>

#include <cmath>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  using cutcell::io::PolygonFormat;
  static constexpr PolygonFormat formats[] = {PolygonFormat::off, PolygonFormat::obj, PolygonFormat::ply};
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    const auto soup = cutcell::io::parse_polygon_file(bytes, "fuzz", formats[data[0] % 3], [](const std::string&) {});
    if (soup.corners.empty() || soup.corners.size() % 3 != 0) std::abort();
    for (const auto& v : soup.corners)
      for (double x : v)
        if (!std::isfinite(x)) std::abort();
    const auto mesh = cutcell::io::weld(soup, nullptr);
    for (const auto& t : mesh.triangles)
      for (auto v : t)
        if (v >= mesh.vertices.size()) std::abort();
  } catch (const cutcell::Error&) {
    // A clear error is a correct answer.
  }
  return 0;
}
