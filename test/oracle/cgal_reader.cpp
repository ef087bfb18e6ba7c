// OFF/OBJ/PLY through CGAL's polygon soup readers, fanned as cutcell fans polygons.
#include <cutcell/error.hpp>
#include "oracle/cgal_reader.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/polygon_soup_io.h>

#include <fstream>

namespace cutcell::oracle {

TriangleSoup read_with_cgal(const std::string& path) {
  using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;
  if (!std::ifstream(path)) fail(ErrorKind::BadInput, path + ": cannot open file");
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(path, points, polygons, CGAL::parameters::verbose(false)))
    fail(ErrorKind::BadInput, path + ": CGAL could not read it as " + path.substr(path.find_last_of('.') + 1) + " (malformed file?)");
  TriangleSoup soup;
  soup.source = path;
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const auto& poly = polygons[f];
    if (poly.size() < 3) fail(ErrorKind::BadInput, path + ": face " + std::to_string(f + 1) + " has fewer than three corners");
    for (std::size_t idx : poly)
      if (idx >= points.size()) fail(ErrorKind::BadInput, path + ": face " + std::to_string(f + 1) + " refers to a missing vertex");
    // Polygons are fanned from their first corner; the STL-like soup keeps facets in file order.
    for (std::size_t c = 1; c + 1 < poly.size(); ++c)
      for (std::size_t idx : {poly[0], poly[c], poly[c + 1]}) {
        const auto& p = points[idx];
        Vec3 v{p.x() + 0.0, p.y() + 0.0, p.z() + 0.0};
        for (double x : v)
          if (!std::isfinite(x)) fail(ErrorKind::BadInput, path + ": face " + std::to_string(f + 1) + " has a non-finite coordinate");
        soup.corners.push_back(v);
      }
  }
  if (soup.corners.empty()) fail(ErrorKind::BadInput, path + ": no faces");
  return soup;
}

}  // namespace cutcell::oracle
