#pragma once
// Validation of the input bodies before meshing (closed, manifold, consistently oriented,
// outward, free of self-intersections) and the union of bodies that intersect.
#include <cutcell/io.hpp>
#include <cutcell/threads.hpp>

#include <functional>
#include <memory>
#include <utility>
#include <vector>

namespace cutcell::geometry {

struct BodyCheck {
  double volume = 0;       // enclosed volume after any flip
  double area = 0;         // surface area
  bool flipped = false;    // the body was oriented inward and has been flipped
  std::size_t shells = 0;  // connected components of the surface
};

// Volume enclosed by a closed, oriented mesh (divergence theorem in a local frame, so large
// coordinate offsets do not cost digits).
double enclosed_volume(const TriangleMesh& mesh);
double surface_area(const TriangleMesh& mesh);
// The smallest and largest coordinates of the mesh's vertices (it has one at least).
std::pair<Vec3, Vec3> vertex_bounds(const TriangleMesh& mesh);

// "; " and the advice to repair the model, for a body read from a file; nothing for a union's body
// (see Body::is_union: the caller says what to do about the union).
std::string repair_advice(const Body& body, const std::string& advice);

// Topology: every edge shared by exactly two triangles that traverse it in opposite directions.
// Throws Error(BadInput) naming the file, facet and edge; flips an inward body with a warning.
BodyCheck check_topology(Body& body, const WarningSink& warn);

// Self-intersections, by the rules of CGAL's self_intersections() (triangles that share an edge
// intersect only when folded flat onto each other, triangles that share a corner only when they
// meet elsewhere too): the smallest `max_pairs` intersecting pairs of triangles (indices into
// mesh.triangles, smaller first), sorted; the same for any thread count. With `changed` (a flag
// per triangle), only pairs with a changed triangle can intersect: the union's rounded result is
// checked where corefinement cut it, not all over again. The mesh must be welded and free of
// collinear triangles (check_topology makes it so).
std::vector<std::pair<std::uint32_t, std::uint32_t>> self_intersections(const TriangleMesh& mesh, const std::vector<std::uint8_t>* changed,
                                                                        std::size_t max_pairs, Threads threads = {});
// The same test set up once and then run part by part (parts of a grid of the triangles' boxes,
// see intersections.cpp) by any threads that call work(), each claiming the parts left: a thread
// can join when it becomes free (the topology check of the same body, say, runs on a copy beside
// the set-up). The mesh must outlive the test; the pairs are those of self_intersections() for any
// number of parts or threads.
// Parts a thread: enough that a thread that starts late still gets an even share of the rest.
inline constexpr std::size_t kSelfIntersectionPartsPerThread = 8;
class SelfIntersectionTest {
 public:
  SelfIntersectionTest(const TriangleMesh& mesh, const std::vector<std::uint8_t>* changed, std::size_t max_pairs, std::size_t parts);
  ~SelfIntersectionTest();
  SelfIntersectionTest(const SelfIntersectionTest&) = delete;
  SelfIntersectionTest& operator=(const SelfIntersectionTest&) = delete;
  // Tests parts until none is left; `before_each_part`, where given, is called before each (work
  // beside more urgent work waits there: see CoreClaims).
  void work(const std::function<void()>& before_each_part = {});
  // No part is claimed after this (those being tested finish): for a test whose answer is no
  // longer wanted.
  void cancel();
  // Once every call of work() has returned: the pairs, or the error of the lowest part that threw.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs();

 private:
  struct State;
  std::unique_ptr<State> state_;
};
// For each pair of meshes (indices into `meshes`), whether a triangle of one meets (touches or
// crosses) a triangle of the other, exactly; and per mesh, a flag per triangle whose box meets the
// box of a triangle of the other mesh of one of the pairs (what a corefinement of them cuts or
// compares). On one thread.
struct SurfaceContacts {
  std::vector<std::uint8_t> meet;               // per pair
  std::vector<std::vector<std::uint8_t>> near;  // per mesh, per triangle
};
SurfaceContacts surface_contacts(const std::vector<const TriangleMesh*>& meshes, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs);
// Whether no two of the flagged triangles of `mesh` intersect (by the rules of self_intersections,
// whose requirements hold): the test a corefinement needs of the triangles near the other operand
// (CGAL's own, `throw_on_self_intersection`, took 15% of the casting set's corefinement). On one
// thread.
bool free_of_crossings_among(const TriangleMesh& mesh, const std::vector<std::uint8_t>& flagged);
// Throws Error(Geometry) naming the file and the facets of the first intersecting pair.
void check_self_intersections(const Body& body, const std::vector<std::uint8_t>* changed = nullptr, Threads threads = {});
// The same from a test run on the body's mesh, or on a copy of it that numbers its triangles the same.
void check_self_intersections(const Body& body, SelfIntersectionTest& test);

// What mend_rounding_slivers changed.
struct SliverMends {
  std::size_t merged = 0;   // vertices merged into a neighbour
  std::size_t flipped = 0;  // edges flipped
  std::size_t removed = 0;  // exactly collinear triangles left by these, repaired by CGAL (in the union step)
};

// Rounding an exact union to doubles moves each point by up to half an ulp, so where the union
// has two intersection points a few ulps apart, or a point a few ulps from an edge (a torus's
// equator on a cube's face, a sphere's pole on a cube's edge), the rounded triangles there fold
// over or collapse. Mends them within `tolerance`: edges no longer than it (in each coordinate)
// collapse into their smaller vertex, triangles that collapse go, as do pairs of opposite
// triangles on the same corners; a triangle whose corner lies within it of the longest edge has
// that edge flipped with its neighbour's. Vertices keep their order; facet numbers are not kept.
// A repair of the union's rounding, never of the inputs: the exact checks decide afterwards.
SliverMends mend_rounding_slivers(TriangleMesh& mesh, double tolerance);

// The triangles of a union's input bodies by their corners' positions, in any order: their
// corners in a position table, the triangles as sorted triples of its ids in another. (A sort of
// the triangles by their corners took 40-50 ms beside the casting set's union, on the cores the
// union needs.)
class InputTriangles {
 public:
  InputTriangles() = default;
  explicit InputTriangles(const std::vector<const TriangleMesh*>& meshes);
  bool contains(const Vec3& a, const Vec3& b, const Vec3& c) const;
  // Per triangle of `mesh`: 1 where it is not one of the inputs (contains() of its corners, each
  // vertex looked up once): the triangles a union changed (see UnionReport::Group).
  std::vector<std::uint8_t> changed(const TriangleMesh& mesh) const;

 private:
  using Key = std::array<std::uint32_t, 3>;  // corner ids, sorted in the table
  bool holds(Key corners) const;  // corner ids in any order, kNone for a position not among the inputs
  struct KeyWords {
    std::array<std::uint64_t, 3> operator()(const Key& k) const { return {k[0], k[1], k[2]}; }
  };
  PositionTable corners_{0};
  IdTable<Key, KeyWords> triangles_{0};
};

struct UnionReport {
  struct Group {
    std::string bodies;  // ids joined by '+'
    std::string method;  // corefinement or nef
    SliverMends mended;  // by the rounding
    std::size_t triangles;
    double exact_volume;  // of the exact (unrounded) union: the midpoint of rigorous interval bounds
                          // (half-width 3e-12 of the volume on the casting set)
    // A triangle of the union found here was not cut by the union.
    InputTriangles input_triangles;
  };
  std::vector<Group> groups;  // one per set of bodies that were unioned
  // Per body after the union: the index of the input body it is (left alone), or -1 for a union.
  std::vector<std::int64_t> input_of;
};

// Whether the bounding boxes of two of the bodies meet (only then can the union have work to do).
bool any_boxes_meet(const std::vector<Body>& bodies);

// Replaces every set of bodies whose surfaces or volumes meet by their exact union (CGAL,
// rounded to doubles afterwards), keeping the lowest body id; disjoint bodies stay as they are.
// Whether two bodies' surfaces meet is tested on one thread (surface_contacts), whether one holds
// the other (for pairs whose surfaces do not meet) on up to `threads`; the corefinements one by
// one, or the clusters of one contact side by side (see contact_union.hpp), each claiming a core in
// `claims` while it runs where given. The bodies must have passed check_topology. With
// `inputs_checked`, their self-intersection tests may still be running beside the union: it is
// called (and blocks until they have passed, or throws their error) before the union builds Nef
// polyhedra, which take no self-intersecting input, and before it replaces `bodies`, which the
// tests read; meanwhile the triangles near other bodies, which the corefinements cut or compare,
// are tested first (free_of_crossings_among).
// Without it, the bodies must have passed those tests.
UnionReport union_intersecting_bodies(std::vector<Body>& bodies, const WarningSink& warn,
                                      Threads threads = {}, const std::function<void()>& inputs_checked = {},
                                      CoreClaims* claims = nullptr);

}  // namespace cutcell::geometry
