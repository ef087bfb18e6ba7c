#pragma once
// Actual shape mapping (the paper's post-processing, figs. 8, 9, 13): a fill field on the cells
// becomes a surface on the true part shape: the free surface (marching tetrahedra on the node
// field, kept on the solid side of the body faces) and the wetted wall (body faces of cells
// holding fluid, kept on the fluid side of the free surface).
#include <cutcell/ccm.hpp>
#include <cutcell/position_table.hpp>
#include <cutcell/threads.hpp>

#include <string>
#include <vector>

namespace cutcell::post {

enum class NodeAverage { Cells, Volume };  // plain mean of the part cells around a node, or open-volume weighted

struct AsmOptions {
  double iso = 0.5;
  NodeAverage average = NodeAverage::Cells;
  bool check_containment = true;  // measure max_outside (costs a nearest-face search per point)
  int threads = 0;                // 0: all cores; the surface is the same for any count
  ThreadPool* pool = nullptr;     // the command's, not owned (one for every step); none: each call starts its own
};

enum class SurfacePart : std::uint8_t { FreeSurface = 0, WettedWall = 1 };

struct AsmSurface {
  std::vector<Vec3> points;
  // Body faces wetted whole are not copied (they are most of a full step's output): their corners
  // stay in the mesh's point array, and such a polygon is marked in_mesh.
  const std::vector<Vec3>* mesh_points = nullptr;
  struct Polygon {
    SurfacePart part;
    std::uint32_t first, count;
    bool in_mesh = false;  // corners in *mesh_points, else in points
  };
  std::vector<Polygon> polygons;
  const Vec3& corner(const Polygon& p, std::uint32_t k) const { return (p.in_mesh ? *mesh_points : points)[p.first + k]; }
  // The same surface with every corner in `points` (for the writers and the quality figures).
  AsmSurface flattened() const;
  // Quality figures of the step.
  double enclosed_volume = 0;   // divergence theorem over all polygons
  std::size_t open_edges = 0;   // edges used by one polygon only (points welded exactly)
  double max_outside = 0;       // largest distance of a free-surface point outside the part, / cell size
  double seconds = 0;
};

class ShapeMapper {
 public:
  ShapeMapper(const io::CcmMesh& mesh, AsmOptions options);
  // One time step: `fill` holds nx*ny*nz fractions of each cell's open volume (0..1). Fills in
  // the geometry, max_outside (if asked) and seconds.
  AsmSurface map(const std::vector<float>& fill) const;

 private:
  struct CellFaces {
    std::uint32_t first, count;  // into faces_
  };
  void node_field(const std::vector<float>& fill, std::vector<float>& nodes) const;
  const io::CcmMesh& mesh_;
  AsmOptions options_;
  std::vector<double> open_;
  std::vector<CellId> open_cells_;        // cells of the part (open volume > 0), in id order
  std::vector<std::size_t> layer_start_;  // per cell layer k: its first entry in open_cells_ (nz + 1 entries)
  std::vector<std::int32_t> faces_of_;   // per cell: index into cell_faces_, or -1
  std::vector<CellFaces> cell_faces_;
  std::vector<std::uint32_t> faces_;     // body face ids, grouped by cell
  std::vector<Vec3> face_centroid_;      // per entry of faces_
};

// Welds the corners of mapped surfaces by exact position. The mesh's points (the corners of
// in_mesh polygons) are entered once; a step then enters only the points it made. A sort of every
// corner of every step was 13 ms of the 22 ms a step spent on the quality figures at 129,500
// cells (casting set, 2 threads), four times the mapping itself.
class PointWeld {
 public:
  // `mesh_points` is the array in_mesh polygons index (AsmSurface::mesh_points); it must outlive
  // the weld. Empty: surfaces without in_mesh polygons only.
  explicit PointWeld(const std::vector<Vec3>& mesh_points);
  // One id per polygon corner, polygons in order: two corners have the same id iff they are at
  // the same position.
  std::vector<std::uint32_t> corner_ids(const AsmSurface& s) const;

 private:
  const std::vector<Vec3>* mesh_points_;
  PositionTable mesh_;
  std::vector<std::uint32_t> id_of_;  // per mesh point
};

// The enclosed volume and the open edges of a mapped surface (not part of the timed mapping).
void measure_quality(AsmSurface& s, const Vec3& origin, const PointWeld& weld);
// The same, welding every corner from scratch.
void measure_quality(AsmSurface& s, const Vec3& origin);

void write_asm_vtp(const std::string& path, const AsmSurface& s);
void write_asm_ply(const std::string& path, const AsmSurface& s);
void write_asm_stl(const std::string& path, const AsmSurface& s);
// The ParaView time series: one DataSet per step.
void write_pvd(const std::string& path, const std::vector<std::string>& files);

}  // namespace cutcell::post
