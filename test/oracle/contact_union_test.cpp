// The union corefined only near the contact (src/geometry/contact_union.cpp) against CGAL's
// corefine_and_compute_union on the whole meshes: the same exact volume, the same triangles once
// rounded, a closed valid mesh; and none where CGAL's union is not a manifold either.
#include "checks.hpp"
#include "geometry/cgal_mesh.hpp"
#include "geometry/contact_union.hpp"
#include "geometry/nearest_double.hpp"
#include "shapes.hpp"

#include <cutcell/mesher.hpp>

#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/helpers.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <array>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace cutcell::geometry {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using detail::ExactMesh;
using namespace cutcell::test;

ExactMesh exact(const TriangleMesh& m) { return detail::halfedge_mesh<ExactMesh>(m); }

// Each face by its corners rounded to doubles, the corners from the smallest, the faces sorted.
std::vector<std::array<Vec3, 3>> rounded_faces(const ExactMesh& m) {
  std::vector<std::array<Vec3, 3>> out;
  for (auto f : m.faces()) {
    std::array<Vec3, 3> c;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(m.halfedge(f), m)) {
      const auto& p = m.point(v);
      c[k++] = {CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())};
    }
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
    out.push_back(c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Every pair of a face of `a` and a face of `b` whose boxes meet is in one group, and every face of
// a group is in such a pair (brute force over all pairs of faces). Returns the number of groups.
std::size_t expect_groups_hold_every_meeting_pair(const ExactMesh& a, const ExactMesh& b, const detail::ContactGroups& groups) {
  const auto boxes = [](const ExactMesh& m) {
    std::vector<CGAL::Bbox_3> out;
    for (auto f : m.faces()) {
      CGAL::Bbox_3 box;
      for (auto v : CGAL::vertices_around_face(m.halfedge(f), m)) box += m.point(v).bbox();
      out.push_back(box);
    }
    return out;
  };
  const auto ba = boxes(a), bb = boxes(b);
  std::array<std::vector<bool>, 2> paired{std::vector<bool>(ba.size()), std::vector<bool>(bb.size())};
  for (std::size_t i = 0; i < ba.size(); ++i)
    for (std::size_t j = 0; j < bb.size(); ++j)
      if (CGAL::do_overlap(ba[i], bb[j])) {
        paired[0][i] = paired[1][j] = true;
        EXPECT_TRUE(groups.of[0][i] != detail::kNoGroup && groups.of[0][i] == groups.of[1][j]) << "faces " << i << " and " << j << " meet in groups "
                                                                                    << int(groups.of[0][i]) << " and " << int(groups.of[1][j]);
      }
  for (int m = 0; m < 2; ++m)
    for (std::size_t f = 0; f < paired[m].size(); ++f) {
      EXPECT_EQ(groups.of[m][f] != detail::kNoGroup, paired[m][f]) << "mesh " << m << ", face " << f;
      if (groups.of[m][f] != detail::kNoGroup) EXPECT_LT(groups.of[m][f], groups.count);
    }
  return groups.count;
}

// Splits the crowded faces of a and b (see without_crowded_faces): what is split is a closed,
// valid mesh of the same exact volume, every corner of the mesh it was among its corners.
detail::Uncrowded expect_uncrowded_keeps_shapes(const ExactMesh& a, const ExactMesh& b) {
  auto split = detail::without_crowded_faces(a, b, {});
  for (int i = 0; i < 2; ++i) {
    if (!split.mesh[i]) continue;
    const ExactMesh &before = i ? b : a, &after = *split.mesh[i];
    EXPECT_TRUE(CGAL::is_valid_polygon_mesh(after));
    EXPECT_TRUE(CGAL::is_closed(after) && CGAL::is_triangle_mesh(after));
    EXPECT_GT(after.number_of_faces(), before.number_of_faces());
    EXPECT_TRUE(PMP::volume(after) == PMP::volume(before)) << "mesh " << i;
    EXPECT_FALSE(PMP::does_self_intersect(after));
    std::set<detail::ExactPoint> corners;
    for (const auto v : after.vertices()) corners.insert(after.point(v));
    for (const auto v : before.vertices()) EXPECT_TRUE(corners.count(before.point(v))) << "mesh " << i << " lost a corner";
  }
  return split;
}

// Where the triangulations must agree too: they do where no split face has four cocircular points,
// whose Delaunay triangulation depends on the order CGAL meets them in, which the groups change.
enum class Triangles { same, same_in_one_corefinement, any };

// `a` and `b` united, as one corefinement (with CGAL's self-intersection test) and as the contact's
// groups corefined on two threads.
void expect_same_as_cgal(const TriangleMesh& a, const TriangleMesh& b, Triangles triangles = Triangles::same) {
  const ExactMesh ea = exact(a), eb = exact(b);
  ExactMesh ca = ea, cb = eb, whole;
  ASSERT_TRUE(PMP::corefine_and_compute_union(ca, cb, whole));
  for (const bool one_corefinement : {true, false}) {
    SCOPED_TRACE(one_corefinement ? "one corefinement" : "groups apart");
    const auto near_contact = detail::union_near_contact(ea, eb, one_corefinement, {}, 2);
    ASSERT_TRUE(near_contact) << "the union near the contact refused a union CGAL can make";
    EXPECT_TRUE(CGAL::is_valid_polygon_mesh(*near_contact));
    EXPECT_TRUE(CGAL::is_closed(*near_contact));
    EXPECT_FALSE(PMP::does_self_intersect(*near_contact));
    EXPECT_TRUE(PMP::volume(*near_contact) == PMP::volume(whole)) << CGAL::to_double(PMP::volume(*near_contact)) << " vs "
                                                                  << CGAL::to_double(PMP::volume(whole));
    if (triangles == Triangles::same || (triangles == Triangles::same_in_one_corefinement && one_corefinement))
      EXPECT_EQ(rounded_faces(*near_contact), rounded_faces(whole));
  }
}

// The prism over a counter-clockwise triangle of the xy plane, from z0 to z1.
TriangleMesh prism(const std::array<std::array<double, 2>, 3>& t, double z0, double z1) {
  TriangleMesh m;
  for (const double z : {z0, z1})
    for (const auto& p : t) m.vertices.push_back({p[0], p[1], z});
  m.triangles = {{0, 2, 1}, {3, 4, 5}};
  for (std::uint32_t i = 0; i < 3; ++i) {
    const std::uint32_t j = (i + 1) % 3;
    m.triangles.push_back({i, j, j + 3});
    m.triangles.push_back({i, j + 3, i + 3});
  }
  return m;
}

// The edge runs along z from the origin; the other volume's faces there leave it towards s1 and
// s2 (the face with the edge's direction first towards s1).
detail::Side side(const Vec3& r, const Vec3& s1, const Vec3& s2) {
  const auto point = [](const Vec3& v) { return detail::ExactPoint(v[0], v[1], v[2]); };
  return detail::side_at_edge(point({0, 0, 0}), point({0, 0, 1}), point(r), point(s1), point(s2));
}

TEST(ContactUnion, SideAtAConvexEdge) {  // the other volume is x > 0, y < 0 near the edge
  using detail::Side;
  const Vec3 s1{1, 0, 0.5}, s2{0, -1, 0.3};
  EXPECT_EQ(side({1, -1, 0.5}, s1, s2), Side::inside);
  EXPECT_EQ(side({-1, 1, 0.5}, s1, s2), Side::outside);
  EXPECT_EQ(side({1, 1, 0.5}, s1, s2), Side::outside);     // inside the plane of one face only
  EXPECT_EQ(side({-1, -1, 0.2}, s1, s2), Side::outside);
  EXPECT_EQ(side({-1, 0, 0.5}, s1, s2), Side::outside);    // in s1's plane, the other way
  EXPECT_EQ(side({2, 0, 0.1}, s1, s2), Side::on_same);     // on s1's face, facing its way
  EXPECT_EQ(side({0, -3, 0.9}, s1, s2), Side::on_opposite);  // on s2's face, facing against it
}

TEST(ContactUnion, SideAtAReflexEdge) {  // the other volume is all but x > 0, y > 0 near the edge
  using detail::Side;
  const Vec3 s1{1, 0, 0.5}, s2{0, 1, 0.3};
  EXPECT_EQ(side({1, 1, 0.5}, s1, s2), Side::outside);
  EXPECT_EQ(side({-1, -1, 0.5}, s1, s2), Side::inside);
  EXPECT_EQ(side({1, -1, 0.5}, s1, s2), Side::inside);  // outside the plane of one face only
  EXPECT_EQ(side({-1, 1, 0.5}, s1, s2), Side::inside);
  EXPECT_EQ(side({-1, 0, 0.5}, s1, s2), Side::inside);  // in s1's plane, the other way
  EXPECT_EQ(side({3, 0, 0.7}, s1, s2), Side::on_same);
}

TEST(ContactUnion, SideAtAFlatEdge) {  // a face split along the edge: the other volume is y < 0
  using detail::Side;
  const Vec3 s1{1, 0, 0.5}, s2{-1, 0, 0.3};
  EXPECT_EQ(side({0.3, -1, 0.5}, s1, s2), Side::inside);
  EXPECT_EQ(side({-0.3, 1, 0.5}, s1, s2), Side::outside);
  EXPECT_EQ(side({5, 0, 0.5}, s1, s2), Side::on_same);
  EXPECT_EQ(side({-5, 0, 0.5}, s1, s2), Side::on_opposite);
}

TEST(ContactUnion, CrossingBoxes) {
  expect_same_as_cgal(box({0, 0, 0}, {2, 2, 2}), transformed(box({-1, -1, -1}, {1, 1, 1}), rotation({1, 2, 3}, 0.7), {2, 1.5, 1.2}));
}

TEST(ContactUnion, SphereThroughAFace) {
  expect_same_as_cgal(box({0, 0, 0}, {2, 2, 2}), uv_sphere({1.1, 0.9, 2.05}, 0.8, 12, 24));
  expect_same_as_cgal(uv_sphere({1.1, 0.9, 2.05}, 0.8, 12, 24), box({0, 0, 0}, {2, 2, 2}));
}

TEST(ContactUnion, TorusAndSphere) {
  expect_same_as_cgal(torus({0, 0, 0}, 2, 0.6, 16, 32), uv_sphere({2, 0.3, 0.2}, 0.9, 14, 28));
}

// A face through two edges of the other body (the plane x = y through a box's vertical edges):
// there the other's two faces make a convex edge, not a split face's flat one.
TEST(ContactUnion, FaceThroughEdges) {
  const TriangleMesh wedge = prism({{{-0.5, -0.5}, {1.5, -0.5}, {1.5, 1.5}}}, -0.5, 1.5);
  expect_same_as_cgal(box({0, 0, 0}, {1, 1, 1}), wedge, Triangles::any);
  expect_same_as_cgal(wedge, box({0, 0, 0}, {1, 1, 1}), Triangles::any);
}

// The octahedron's top vertex has near faces in two fans apart (the faces over x, y > 0 and
// x, y < 0, each with a small box through it). Copies of the vertex, one a fan, made CGAL's
// self-intersection test throw here. A box's corner lies on a face (|x| + |y| + |z| = 1), where the
// fans' two groups triangulate a few tiny faces otherwise than one corefinement.
TEST(ContactUnion, NearFacesInTwoFansRoundAVertex) {
  const TriangleMesh boxes = merged(box({0.3, 0.3, 0.2}, {0.4, 0.4, 0.45}), box({-0.4, -0.4, 0.2}, {-0.3, -0.3, 0.45}));
  expect_same_as_cgal(octahedron({0, 0, 0}, 1), boxes, Triangles::same_in_one_corefinement);
  expect_same_as_cgal(boxes, octahedron({0, 0, 0}, 1), Triangles::same_in_one_corefinement);
}

// Faces on the same planes, facing the same way: one copy of the common part stays.
TEST(ContactUnion, CoplanarFacesFacingTheSameWay) {
  expect_same_as_cgal(box({0, 0, 0}, {1, 1, 1}), box({0.5, 0.25, 0}, {1.5, 0.75, 1}), Triangles::any);
}

// Faces on one plane facing each other (bodies touching over a face): both copies go.
TEST(ContactUnion, FacesAgainstEachOther) {
  expect_same_as_cgal(box({0, 0, 0}, {1, 1, 1}), box({1, 0.25, 0.25}, {2, 0.75, 0.75}), Triangles::any);
}

// A body of `a` inside `b` without touching it (classified by CGAL's side test) beside one that
// crosses it, and one apart from both.
TEST(ContactUnion, HeldApartAndCrossingComponents) {
  const TriangleMesh a = merged(merged(box({1.5, 1.5, 1.5}, {2.5, 2.5, 2.5}), box({3, 1, 1}, {5, 2, 2})), box({7, 0, 0}, {8, 1, 1}));
  expect_same_as_cgal(a, box({0, 0, 0}, {4, 4, 4}));
  expect_same_as_cgal(box({0, 0, 0}, {4, 4, 4}), a);
}

// Nothing near the other (no faces to corefine): the side test alone decides.
TEST(ContactUnion, OneInsideTheOtherApart) {
  expect_same_as_cgal(box({1, 1, 1}, {2, 2, 2}), box({0, 0, 0}, {4, 4, 4}));
  expect_same_as_cgal(box({0, 0, 0}, {4, 4, 4}), box({1, 1, 1}, {2, 2, 2}));
}

// Touching along an edge only: the union is not a manifold, and the caller must ask CGAL.
TEST(ContactUnion, RefusesBodiesTouchingAlongAnEdge) {
  EXPECT_FALSE(detail::union_near_contact(exact(box({0, 0, 0}, {1, 1, 1})), exact(box({1, 1, 0}, {2, 2, 1})), true));
  EXPECT_FALSE(detail::union_near_contact(exact(box({0, 0, 0}, {1, 1, 1})), exact(box({1, 1, 0}, {2, 2, 1})), false, {}, 2));
}

// The casting set's two disjoint classes (see union.cpp's disjoint_classes): bosses, sprue, ribs
// and gates against the plate and the runner.
TEST(ContactUnion, CastingSet) {
  const std::string dir = std::string(CUTCELL_SOURCE_DIR) + "/reference_models/casting/";
  std::vector<std::string> files;
  for (const char* name : {"boss_1", "boss_2", "boss_3", "boss_4", "gate_1", "gate_2", "gate_3", "plate", "rib_1", "rib_2", "rib_3", "rib_4",
                           "runner", "sprue"})
    files.push_back(dir + name + ".stl");
  const auto bodies = read_bodies(files, Reporter{}, 1);
  TriangleMesh held, holder;
  for (const Body& b : bodies) {
    const bool plate_or_runner = b.source.find("plate") != std::string::npos || b.source.find("runner") != std::string::npos;
    TriangleMesh& m = plate_or_runner ? holder : held;
    m = merged(m, b.mesh);
  }
  expect_same_as_cgal(holder, held, Triangles::any);  // the plate's faces are split first
  // As the files are, two clusters: the plate's top with the bosses and the ribs; its side and the
  // runner with the gates and the sprue. Its faces split, nine (the plate's top and bottom round
  // each boss, each rib, the rest), in eight groups.
  const ExactMesh a = exact(holder), b = exact(held);
  EXPECT_EQ(expect_groups_hold_every_meeting_pair(a, b, detail::contact_groups(a, b, {}, false)), 2u);
  EXPECT_EQ(detail::contact_groups(a, b, {}, true).count, 1u);
  const auto split = expect_uncrowded_keeps_shapes(a, b);
  ASSERT_TRUE(split.mesh[0]) << "the plate's faces are crowded";
  EXPECT_FALSE(split.mesh[1]) << "the bodies on it are not";
  EXPECT_EQ(expect_groups_hold_every_meeting_pair(*split.mesh[0], b, detail::contact_groups(*split.mesh[0], b, {}, false)),
            detail::kMaxCorefinements);
}

// Spheres on a torus's ring, each its own cluster, some of them with faces next to another's:
// more clusters than corefinements (shared out by their sizes), borders between groups.
TEST(ContactUnion, ManyClustersRoundATorus) {
  const TriangleMesh ring = torus({0, 0, 0}, 2, 0.6, 12, 40);
  TriangleMesh spheres;
  for (int k = 0; k < 11; ++k) {
    const double angle = 2 * M_PI * k / 11 + 0.05;
    spheres = merged(spheres, uv_sphere({2 * std::cos(angle), 2 * std::sin(angle), 0.55}, 0.25 + 0.01 * k, 6, 12));
  }
  const ExactMesh a = exact(ring), b = exact(spheres);
  const auto groups = detail::contact_groups(a, b, {}, false);
  EXPECT_EQ(expect_groups_hold_every_meeting_pair(a, b, groups), detail::kMaxCorefinements);
  // Flags given: only the flagged faces are compared (a superset of the pairs' faces is enough).
  std::vector<std::uint8_t> all_a(a.num_faces(), 1), all_b(b.num_faces(), 1);
  EXPECT_EQ(detail::contact_groups(a, b, {&all_a, &all_b}, false).of, groups.of);
  expect_same_as_cgal(ring, spheres);
  expect_same_as_cgal(spheres, ring);
}

// Two boxes through one face of a third, on either side of its diagonal: the face's triangles'
// boxes are the whole face's, so both boxes are one cluster with it; split where they join the
// two (see without_crowded_faces), the face's halves hold them apart.
TEST(ContactUnion, BoxesOfAFaceMakeOneClusterUntilItIsSplit) {
  const TriangleMesh two = merged(box({0.2, 0.1, 0.8}, {0.3, 0.2, 1.2}), box({0.7, 0.8, 0.8}, {0.8, 0.9, 1.2}));
  const ExactMesh a = exact(box({0, 0, 0}, {1, 1, 1})), b = exact(two);
  EXPECT_EQ(expect_groups_hold_every_meeting_pair(a, b, detail::contact_groups(a, b, {}, false)), 1u);
  const auto split = expect_uncrowded_keeps_shapes(a, b);
  ASSERT_TRUE(split.mesh[0]);
  EXPECT_FALSE(split.mesh[1]);
  EXPECT_EQ(expect_groups_hold_every_meeting_pair(*split.mesh[0], b, detail::contact_groups(*split.mesh[0], b, {}, false)), 2u);
  expect_same_as_cgal(box({0, 0, 0}, {1, 1, 1}), two, Triangles::any);
}

// A face crowded by one body (a fine sphere half through a box's top, 400 faces round its equator
// in the top's two triangles) is split near it only, down to about twice the size of the sphere's
// faces there, however the meshes come; flags given grow with the faces they flag, and flags that
// do not fit a mesh stay unused.
TEST(ContactUnion, ACrowdedFaceIsSplitNearWhatCrowdsIt) {
  const TriangleMesh slab = box({0, 0, 0}, {1, 1, 0.5}), ball = uv_sphere({0.3, 0.6, 0.5}, 0.1, 40, 200);
  const ExactMesh a = exact(slab), b = exact(ball);
  const auto split = expect_uncrowded_keeps_shapes(a, b);
  ASSERT_TRUE(split.mesh[0]);
  EXPECT_FALSE(split.mesh[1]);
  EXPECT_GT(split.mesh[0]->number_of_faces(), 40u);
  EXPECT_LT(split.mesh[0]->number_of_faces(), 2000u) << "split far from the sphere too";
  const auto swapped = expect_uncrowded_keeps_shapes(b, a);
  ASSERT_TRUE(swapped.mesh[1]);
  EXPECT_EQ(rounded_faces(*swapped.mesh[1]), rounded_faces(*split.mesh[0]));
  std::vector<std::uint8_t> all_a(a.num_faces(), 1), all_b(b.num_faces(), 1), none;
  const auto flagged = detail::without_crowded_faces(a, b, {&all_a, &all_b});
  ASSERT_TRUE(flagged.mesh[0]);
  EXPECT_EQ(flagged.near[0], std::vector<std::uint8_t>(flagged.mesh[0]->num_faces(), 1));
  EXPECT_TRUE(flagged.near[1].empty());
  EXPECT_EQ(detail::contact_groups(*flagged.mesh[0], b, {&flagged.near[0], &all_b}, false).of,
            detail::contact_groups(*flagged.mesh[0], b, {}, false).of);
  const auto unfit = detail::without_crowded_faces(a, b, {&none, &all_b});
  ASSERT_TRUE(unfit.mesh[0]);
  EXPECT_TRUE(unfit.near[0].empty());
  expect_same_as_cgal(slab, ball, Triangles::any);
  expect_same_as_cgal(ball, slab, Triangles::any);
}

// The nearest doubles of an edge's line through a face's plane, from integers, against those of
// CGAL's exact intersection point: random doubles of mixed magnitudes and signs, lattice points
// (ties and exact doubles common), a line parallel to the plane, a constructed corner.
TEST(ContactUnion, NearestDoublesOfALineThroughAPlaneAsCgals) {
  using P = detail::ExactPoint;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::uniform_int_distribution<int> exponent(-30, 30), lattice(-4, 4);
  int compared = 0;
  for (int round = 0; round < 3000; ++round) {
    const bool on_lattice = round % 3 == 0;
    const double scale = std::ldexp(1.0, exponent(rng));
    const auto random_point = [&] {
      if (on_lattice) return P(lattice(rng) * 0.25, lattice(rng) * 0.5, lattice(rng) * 0.125);
      return P(scale * unit(rng), scale * unit(rng) * 1e-3, scale * unit(rng) + 0.1);
    };
    const P p = random_point(), q = random_point(), a = random_point(), b = random_point(), c = random_point();
    if (CGAL::collinear(a, b, c) || p == q) continue;
    const auto ours = detail::nearest_line_plane_point(p, q, a, b, c);
    const auto theirs = CGAL::intersection(detail::ExactKernel::Line_3(p, q), detail::ExactKernel::Plane_3(a, b, c));
    const P* point = theirs ? boost::get<P>(&*theirs) : nullptr;
    if (!point) {
      EXPECT_FALSE(ours) << "round " << round << ": no point (parallel, or the line in the plane)";
      continue;
    }
    ASSERT_TRUE(ours) << "round " << round;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(ours->at[i], detail::nearest_double((*point)[i])) << "round " << round << ", coordinate " << i;
      EXPECT_EQ(std::pair(ours->lo[i], ours->hi[i]), CGAL::to_interval(CGAL::exact((*point)[i]))) << "round " << round << ", coordinate " << i;
    }
    ++compared;
  }
  EXPECT_GT(compared, 2500);
  const P o(0, 0, 0), x(1, 0, 0), y(0, 1, 0);
  EXPECT_FALSE(detail::nearest_line_plane_point(P(0, 0, 1), P(1, 1, 1), o, x, y)) << "parallel";
  const P constructed = CGAL::centroid(o, x, o);  // x = 1 / 3: no double
  EXPECT_FALSE(detail::nearest_line_plane_point(constructed, P(0.1, 0.2, -1), P(0, 0, 0.5), x, y)) << "a constructed corner";
}

// Crowded faces off the lattice: a plate turned out of the axes (its edges' midpoints are no
// doubles, so rounding moves them), a fine sphere and two small boxes through its top. The plate's
// faces are split, the union is CGAL's, and the whole run meshes it: the rounded union passes its
// checks, and the fractions hold its volume.
TEST(ContactUnion, CrowdedFacesOffTheLatticeMesh) {
  const auto turn = rotation({0.3, -0.5, 0.8}, 0.7);
  const Vec3 shift{0.1, 1.0 / 3, -0.2};
  const TriangleMesh plate = transformed(box({0.1, 0.1, 0.1}, {1.3, 0.9, 0.4}), turn, shift);
  const TriangleMesh ball = transformed(uv_sphere({0.4, 0.5, 0.4}, 0.15, 24, 128), turn, shift);
  const TriangleMesh pins = transformed(merged(box({0.9, 0.2, 0.3}, {0.95, 0.25, 0.6}), box({1.1, 0.7, 0.3}, {1.17, 0.75, 0.6})), turn, shift);
  const TriangleMesh on_top = merged(ball, pins);
  const auto split = expect_uncrowded_keeps_shapes(exact(plate), exact(on_top));
  ASSERT_TRUE(split.mesh[0]) << "the plate's faces are crowded";
  expect_same_as_cgal(plate, on_top, Triangles::any);
  const auto r = mesh_bodies({make_body(plate, 1, "plate"), make_body(ball, 2, "ball"), make_body(pins, 3, "pins")}, cells_grid(20000), silent());
  ASSERT_EQ(r.unions.groups.size(), 1u);
  EXPECT_NEAR(r.mesh_volume, r.unions.groups[0].exact_volume, 1e-12 * r.mesh_volume);
  expect_consistent(r);
}

}  // namespace
}  // namespace cutcell::geometry
