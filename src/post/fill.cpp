#include <cutcell/error.hpp>
#include <cutcell/fill.hpp>

#include "io/atomic_file.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace cutcell::post {

LevelFiller::LevelFiller(const io::CcmMesh& mesh, int axis) : mesh_(mesh), axis_(axis) {
  const Grid& g = mesh.grid;
  const double cv = g.cell_volume();
  open_ = mesh.open_fraction();
  for (double& v : open_) v *= cv;
  record_of_.assign(g.cell_count(), -1);
  for (std::size_t r = mesh.records.size(); r-- > 0;)
    if (mesh.type[mesh.records[r].cell] == 1) record_of_[mesh.records[r].cell] = std::int32_t(r);
  cumulative_.assign(g.dims[axis] + 1, 0);
  std::vector<double> slab(g.dims[axis], 0);
  for (CellId c = 0; c < g.cell_count(); ++c) slab[g.cell_index(c)[axis]] += open_[c];
  for (std::int64_t s = 0; s < g.dims[axis]; ++s) cumulative_[s + 1] = cumulative_[s] + slab[s];
  total_ = cumulative_.back();
}

double LevelFiller::cell_volume_below(CellId c, double level) const {
  const Grid& g = mesh_.grid;
  const int a = axis_, b = next_axis(a), cc = next_axis(b);
  const auto idx = g.cell_index(c);
  const double lo = g.plane[a][idx[a]], hi = g.plane[a][idx[a] + 1];
  if (open_[c] == 0 || level <= lo) return 0;
  if (level >= hi) return open_[c];
  const std::int32_t r0 = record_of_[c];
  if (r0 < 0) return open_[c] * (level - lo) / (hi - lo);  // a full cell
  // Divergence theorem with F = (x_a - level) e_a over (cell ∩ solid ∩ {x_a <= level}): the cap
  // and the side faces add nothing; the low face adds (level - lo) A_low; each body face clipped
  // at the level adds S_a (c_a - level), c its centroid.
  double volume = 0;
  for (std::size_t r = std::size_t(r0); r < mesh_.records.size() && mesh_.records[r].cell == c; ++r) {
    const auto& rec = mesh_.records[r];
    volume += (level - lo) * rec.af[2 * a] * g.spacing[b] * g.spacing[cc];
    std::vector<Vec3> clipped;
    for (std::uint32_t f = 0; f < rec.face_count; ++f) {
      const auto& face = mesh_.faces[rec.first_face + f];
      clipped.clear();
      for (std::uint32_t k = 0; k < face.point_count; ++k) {
        const Vec3& p = mesh_.points[face.first_point + k];
        const Vec3& q = mesh_.points[face.first_point + (k + 1 == face.point_count ? 0 : k + 1)];
        const bool pin = p[a] <= level, qin = q[a] <= level;
        if (pin) clipped.push_back(p);
        if (pin != qin) clipped.push_back(p + ((level - p[a]) / (q[a] - p[a])) * (q - p));
      }
      if (clipped.size() < 3) continue;
      // Fan triangles in the cell's local frame (for precision): each adds S_a times its centroid height.
      const Vec3 o{g.plane[0][idx[0]], g.plane[1][idx[1]], g.plane[2][idx[2]]};
      double moment = 0;  // integral of (x_a - level) n_a dA
      const Vec3 p0 = clipped[0] - o;
      for (std::size_t k = 1; k + 1 < clipped.size(); ++k) {
        const Vec3 p1 = clipped[k] - o, p2 = clipped[k + 1] - o;
        const Vec3 tri = 0.5 * cross(p1 - p0, p2 - p0);
        moment += tri[a] * ((p0[a] + p1[a] + p2[a]) / 3 + o[a] - level);
      }
      volume += moment;
    }
  }
  return std::clamp(volume, 0.0, open_[c]);
}

double LevelFiller::slab_volume_below(std::int64_t slab, double level) const {
  const Grid& g = mesh_.grid;
  const int b = next_axis(axis_), c = next_axis(b);
  double v = 0;
  std::array<std::int64_t, 3> idx{};
  idx[axis_] = slab;
  for (idx[c] = 0; idx[c] < g.dims[c]; ++idx[c])
    for (idx[b] = 0; idx[b] < g.dims[b]; ++idx[b]) v += cell_volume_below(g.cell_id(idx[0], idx[1], idx[2]), level);
  return v;
}

FillStep LevelFiller::at_level(double level) const {
  const Grid& g = mesh_.grid;
  FillStep step;
  step.level = level;
  step.fill.assign(g.cell_count(), 0.0f);
  for (CellId c = 0; c < g.cell_count(); ++c) {
    if (open_[c] == 0) continue;
    const double below = cell_volume_below(c, level);
    step.fluid_volume += below;
    step.fill[c] = float(std::clamp(below / open_[c], 0.0, 1.0));
  }
  return step;
}

double LevelFiller::level_for_volume(double volume) const {
  const auto& plane = mesh_.grid.plane[axis_];
  if (volume <= 0) return plane.front();
  if (volume >= total_) return plane.back();
  const std::int64_t s = std::upper_bound(cumulative_.begin(), cumulative_.end(), volume) - cumulative_.begin() - 1;
  double lo = plane[s], hi = plane[s + 1];
  for (int it = 0; it < 80 && hi - lo > 1e-15 * (std::abs(lo) + std::abs(hi)); ++it) {
    const double mid = 0.5 * (lo + hi);
    (cumulative_[s] + slab_volume_below(s, mid) < volume ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::vector<FillStep> sequence_fill(const io::CcmMesh& mesh, int axis, int steps) {
  if (steps < 1) fail(ErrorKind::Usage, "--sequence needs at least one step");
  const LevelFiller filler(mesh, axis);
  std::vector<FillStep> out;
  for (int k = 1; k <= steps; ++k) out.push_back(filler.at_level(filler.level_for_volume(filler.open_volume() * k / steps)));
  return out;
}

void write_fill(const std::string& dir, const io::CcmMesh& mesh, int axis, const std::vector<FillStep>& steps) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) fail(ErrorKind::BadInput, dir + ": cannot create output folder");
  std::vector<std::unique_ptr<io::AtomicFile>> files;
  std::string json = "{\n  \"dims\": [" + std::to_string(mesh.grid.dims[0]) + ", " + std::to_string(mesh.grid.dims[1]) + ", " +
                     std::to_string(mesh.grid.dims[2]) + "],\n  \"axis\": \"" + std::string(1, "xyz"[axis]) +
                     "\",\n  \"format\": \"float32 little-endian, i fastest\",\n  \"steps\": [\n";
  char buf[256];
  for (std::size_t k = 0; k < steps.size(); ++k) {
    std::snprintf(buf, sizeof buf, "fill_%04zu.raw", k + 1);
    files.push_back(std::make_unique<io::AtomicFile>(fs::path(dir) / buf));
    files.back()->write([&](std::ostream& o) { o.write(reinterpret_cast<const char*>(steps[k].fill.data()), std::streamsize(4 * steps[k].fill.size())); });
    char line[512];
    std::snprintf(line, sizeof line, "    {\"file\": \"%s\", \"level\": %.17g, \"fluid_volume\": %.17g}%s\n", buf, steps[k].level,
                  steps[k].fluid_volume, k + 1 < steps.size() ? "," : "");
    json += line;
  }
  const LevelFiller filler(mesh, axis);
  std::snprintf(buf, sizeof buf, "  ],\n  \"open_volume\": %.17g\n}\n", filler.open_volume());
  json += buf;
  files.push_back(std::make_unique<io::AtomicFile>(fs::path(dir) / "fill.json"));
  files.back()->write([&](std::ostream& o) { o << json; });
  for (auto& f : files) f->commit();
}

}  // namespace cutcell::post
