#pragma once
// Reading models: STL (binary and ASCII), OFF, OBJ and PLY (text and binary), all with our own
// readers (CGAL 5.5's accept malformed files or crash on them; see the readers' sources), welded
// into indexed triangle meshes, one Body per input file (or per `solid` block of an ASCII STL).
#include <cutcell/notation.hpp>
#include <cutcell/position_table.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cutcell {

// A triangle soup as read: three corners per facet, facets numbered from 1 in file order.
struct TriangleSoup {
  std::string source;        // file name, for messages
  std::string name;          // solid name (ASCII STL) or empty
  std::vector<Vec3> corners; // 3 per facet
};

// A welded mesh: vertices unique by exact coordinate equality (-0.0 == 0.0).
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<Tri> triangles;
  std::vector<std::uint32_t> facet;  // 1-based facet number in the source file of each triangle
  // Exact signs of each triangle's normal components (derived; filled by prepare_normal_signs).
  std::vector<std::array<std::int8_t, 3>> normal_sign;
};

struct Body {
  int id = 0;  // 1-based, in input order
  std::string source;
  TriangleMesh mesh;
  // Made by the union step: what breaks it is the union or its rounding (every input passed the
  // checks), so the checks' advice to repair a model does not apply.
  bool is_union = false;
};

using WarningSink = std::function<void(const std::string&)>;

namespace io {

// Reads a binary or ASCII STL (decided by content, see stl_reader.cpp); one soup per solid block.
std::vector<TriangleSoup> read_stl(const std::string& path, const WarningSink& warn);
// Parses STL bytes already in memory (used by read_stl and the tests).
std::vector<TriangleSoup> parse_stl(const std::string& bytes, const std::string& source,
                                    const WarningSink& warn);
enum class PolygonFormat { off, obj, ply };
// Parses an OFF, OBJ or PLY file's bytes; polygons with more than three corners are fanned from
// their first corner. Colours, normals, texture coordinates and other elements are ignored.
TriangleSoup parse_polygon_file(const std::string& bytes, const std::string& source, PolygonFormat format,
                                const WarningSink& warn);
// The same polygons fanned and welded as they are fanned (weld() of parse_polygon_file()'s soup,
// without the soup: the same mesh, warnings and errors).
TriangleMesh parse_polygon_mesh(const std::string& bytes, const std::string& source, PolygonFormat format, const WarningSink& warn);
// Any supported format, by extension (.stl, .off, .obj, .ply; case-insensitive).
std::vector<TriangleSoup> read_model(const std::string& path, const WarningSink& warn);

// The whole file as bytes; Error(BadInput) naming the file if it cannot be read.
std::string read_file(const std::string& path);

// Welds corners by exact equality; facets that collapse (two equal corners) are dropped with a warning.
TriangleMesh weld(const TriangleSoup& soup, const WarningSink& warn);

// What weld() does, facet by facet as a reader finds them (numbered from 1 in that order), for
// readers that weld as they read: the same mesh, the same warning.
class Welder {
 public:
  Welder(std::string source, std::size_t facets_expected);
  void add_facet(const Vec3& a, const Vec3& b, const Vec3& c);
  // For readers whose facets index a list of points (OFF, OBJ, PLY), instead of add_facet: each
  // listed point is entered once (a corner by position was a hash probe each: a quarter of reading
  // fandisk_large), and add_facet_of(i, j, k) takes indices into the list. The vertices come in
  // the order of their first use by a facet, as with add_facet, so the mesh is the same. The two
  // ways do not mix (std::logic_error), and list_points comes once, before any facet.
  void list_points(const std::vector<Vec3>& points);
  void add_facet_of(std::uint64_t i, std::uint64_t j, std::uint64_t k);
  TriangleMesh finish(const WarningSink& warn) &&;

 private:
  void add_triangle(const Tri& t);

  std::string source_;
  PositionTable index_;
  TriangleMesh mesh_;
  std::size_t facets_ = 0, dropped_ = 0, first_dropped_ = 0;
  std::vector<std::uint32_t> listed_;  // per listed point: its id in index_
  std::vector<std::uint32_t> vertex_;  // per id in index_: its vertex, or none yet (listed points)
  bool indexed_ = false;               // list_points() was called
};

// A binary STL welded block by block as it is read, without the file or its corners in memory
// (on the machines measured a first touch of a 4 KiB page costs about 10 us, and the two copies of
// a 50,000-facet file were 1,500 of them: 29 -> 10 ms for the pulley in a fresh process, 1.6 ms
// less in the CLI, whose heaps grow in huge pages, see src/cli/large_pages.cpp); none where the file is not
// a regular file whose size matches its facet count, or changed while it was read: then
// read_stl() and weld() take it whole. Errors as parse_stl() gives them.
std::optional<TriangleMesh> weld_binary_stl(const std::string& path, const WarningSink& warn);

// A model file's solids, welded: read_model() and weld(), or weld_binary_stl() where it can.
struct WeldedSolid {
  std::string name;  // solid name (ASCII STL) or empty
  TriangleMesh mesh;
};
std::vector<WeldedSolid> read_welded_model(const std::string& path, const WarningSink& warn);

}  // namespace io
}  // namespace cutcell
