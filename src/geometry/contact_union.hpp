#pragma once
// The union of two closed exact meshes corefined only where they are near each other (only for
// the CGAL translation units).
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include "geometry/nearest_double.hpp"

#include <cutcell/threads.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace cutcell::geometry::detail {

using ExactKernel = CGAL::Exact_predicates_exact_constructions_kernel;
using ExactPoint = ExactKernel::Point_3;
using ExactMesh = CGAL::Surface_mesh<ExactPoint>;

using NearFaces = std::array<const std::vector<std::uint8_t>*, 2>;

// The faces of `a` and of `b` that the union corefines, in groups that corefine apart: the faces
// whose boxes meet a box of the other mesh's faces, connected through such pairs, are one cluster
// (no intersection of one cluster's faces lies on another's), and the clusters are shared out to
// at most kMaxCorefinements groups, the largest first, each to the group with the fewest faces so
// far. The groups depend on the meshes only, not on the threads. `near` (where given and of the
// meshes' sizes): flags per face of `a` and of `b` holding at least those faces (surface_contacts'
// flags for meshes of input bodies), the only ones whose boxes are then compared. `one_group`: all
// clusters in one group. At most 8 groups: each corefinement has its own set-up, and a model of
// many small contacts (pins in a plate) would otherwise pay it for each.
constexpr std::size_t kMaxCorefinements = 8;
constexpr std::uint8_t kNoGroup = 0xff;  // a face far from the other mesh
struct ContactGroups {
  std::array<std::vector<std::uint8_t>, 2> of;  // per face of a and of b (by index): its group, or kNoGroup
  std::size_t count = 0;
};
ContactGroups contact_groups(const ExactMesh& a, const ExactMesh& b, const NearFaces& near, bool one_group);

// Copies of `a` and `b` with the faces split that would make the corefinement slow: faces whose
// boxes meet more than 128 boxes of the other mesh's faces (a triangulation of all their
// intersection points at once, with cocircular and collinear ones among them: the casting set's
// plate, whose top is two triangles under four bosses and four ribs), and faces whose boxes meet
// faces of two pieces of the other mesh (which they join into one cluster). Each such face is split
// in halves across its longest edge, at the exact midpoint (the surface keeps its shape; the face
// across the edge is split too), while it is larger than twice the median size of the faces it
// meets. None for a mesh without such faces. `near` as for contact_groups: flags that fit a mesh
// grow with it (a half takes its face's flag). The casting set: 192 splits of the plate, nine
// clusters instead of two, the union 16 ms faster (A/B, 11 rounds at 129,500 cells, 10 better).
struct Uncrowded {
  std::array<std::optional<ExactMesh>, 2> mesh;
  std::array<std::vector<std::uint8_t>, 2> near;  // for a mesh split, where the flags given fit it
};
Uncrowded without_crowded_faces(const ExactMesh& a, const ExactMesh& b, const NearFaces& near);

// The union of `a` and `b` (each closed, oriented, a 2-manifold without pinched vertices, free of
// self-intersections where it is near the other), their crowded faces split first (see
// without_crowded_faces, which changes the triangles but not the union): each group of contact_groups() is corefined by
// CGAL, the groups side by side on `threads` (the casting set's contact is nine clusters in eight
// groups once the plate's crowded faces are split; two before: the plate's top with the bosses and
// ribs, the plate's side and the runner with the gates and the sprue); each patch between intersection edges is classified by exact predicates at one of its
// intersection edges (or by CGAL's side test of the other mesh where it has none), and the faces
// far from the other mesh are kept or dropped with the patch they belong to. CGAL's
// corefine_and_compute_union also filters the boxes of every face and edge of both meshes and
// builds its output from all their faces (about 35 of its 145 ms on the casting set); this does
// that work for the faces near the contact only.
// None where the result would not be a closed 2-manifold (bodies touching along an edge or at a
// point, a patch whose edges disagree): the caller then asks CGAL's union, which decides.
// `check_self_intersections`: CGAL tests the faces it corefines and throws; they are then one
// group, since its test sees the faces of one corefinement only.
// Each corefinement holds a core of `claims` (where given) while it runs.
// `nearest` (where given): per vertex of the union, its nearest doubles where the corefinement
// knew them (see nearest_line_plane_point).
std::optional<ExactMesh> union_near_contact(const ExactMesh& a, const ExactMesh& b, bool check_self_intersections, const NearFaces& near = {},
                                            Threads threads = 1, CoreClaims* claims = nullptr, std::vector<NearestPoint>* nearest = nullptr);

// Where a face lies against the other mesh's volume: on_* on a face of it, facing its way or not.
enum class Side : std::uint8_t { unknown, outside, inside, on_same, on_opposite };

// The side of the other mesh's volume that a face lies on next to one of its edges on the other
// mesh: the edge runs p -> q in the face, whose third corner is r; the other mesh's face with
// p -> q has its third corner at s1, the one with q -> p at s2. Seen along the edge, the other
// volume is the wedge from s1's half-plane to s2's on the inner side of both faces.
Side side_at_edge(const ExactPoint& p, const ExactPoint& q, const ExactPoint& r, const ExactPoint& s1, const ExactPoint& s2);

}  // namespace cutcell::geometry::detail
