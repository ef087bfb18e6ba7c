#include <cutcell/error.hpp>
#include <cutcell/clip.hpp>
#include <cutcell/mesher.hpp>
#include <cutcell/parallel.hpp>

#include "geometry/predicates.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <tuple>

#include <unistd.h>
#include <cmath>
#include <limits>

namespace cutcell {
namespace {

class StageClock {
 public:
  StageClock(MeshResult& r, const Reporter& rep) : result_(r), reporter_(rep) {}
  template <class F>
  auto run(const std::string& stage, F&& f) {
    if (reporter_.progress) reporter_.progress(stage);
    const auto t0 = std::chrono::steady_clock::now();
    struct Record {
      StageClock* self;
      std::string stage;
      std::chrono::steady_clock::time_point t0;
      ~Record() {
        self->result_.timings.push_back({stage, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()});
      }
    } record{this, stage, t0};
    return f();
  }

 private:
  MeshResult& result_;
  const Reporter& reporter_;
};

void model_bounds(const std::vector<Body>& bodies, Vec3& lo, Vec3& hi) {
  std::tie(lo, hi) = geometry::vertex_bounds(bodies.front().mesh);
  for (const auto& b : bodies) {
    const auto [l, h] = geometry::vertex_bounds(b.mesh);
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], l[a]), hi[a] = std::max(hi[a], h[a]);
  }
}

// Runs [begin, end) of cells along the x row (j, k) whose low node lies inside, by the x-line walk.
template <class Fn>
void for_each_inside_run(const Grid& g, const mesh::LineCrossings& lc, std::int64_t j, std::int64_t k, Fn&& fn) {
  const std::int64_t line = g.line_id(0, j, k);
  std::int64_t next = 0;
  for (std::int64_t c = lc.offset[line]; c < lc.offset[line + 1]; ++c) {
    const auto& x = lc.crossings[c];
    if (x.winding_before) {
      const std::int64_t end = std::min(x.interval + 1, g.dims[0]);
      if (end > next) fn(next, end);
    }
    next = std::max(next, x.interval + 1);
  }
}

// Non-cut cells take the state of their low corner node, which the x-line walk gives exactly.
// Returns the volume of the cells that lie inside this body by that rule. The cells are written
// side by side, layer by layer (the first write of a page is a page fault, 3 GB of them at 10^9
// cells); the volume is summed after, on one thread, in row order as always.
double classify_by_lines(const Grid& g, const mesh::Crossings& crossings, std::uint16_t body_id, MeshResult& r, Threads threads) {
  const auto& lc = crossings.lines[0];
  parallel_for(std::size_t(g.dims[2]), threads, [&](std::size_t k) {
    for (std::int64_t j = 0; j < g.dims[1]; ++j) {
      const CellId row = g.cell_id(0, j, std::int64_t(k));
      for_each_inside_run(g, lc, j, std::int64_t(k), [&](std::int64_t begin, std::int64_t end) {
        r.state.fill(std::size_t(row + begin), std::size_t(row + end), CellType::Inner, body_id);
      });
    }
  });
  CompensatedSum inside;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      // The row's widths telescope: the run's length is exact from the plane table.
      for_each_inside_run(g, lc, j, k, [&](std::int64_t begin, std::int64_t end) {
        inside.add((g.plane[0][end] - g.plane[0][begin]) * g.width(1, j) * g.width(2, k));
      });
  return inside.value();
}

// This body's share of the sum of fractions x cell volumes: its line-inside cells, with its
// cut-cell records replacing the line state of their cells.
double body_fraction_volume(const Grid& g, const mesh::Crossings& crossings, const mesh::BodyCells& cells, double inside) {
  CompensatedSum sum;
  sum.add(inside);
  for (const auto& c : cells.cells) {
    const auto idx = g.cell_index(c.cell);
    sum.add((c.vf - crossings.node_state(0, g.line_id(0, idx[1], idx[2]), idx[0])) * g.cell_volume(idx));
  }
  return sum.value();
}

// Refuses a grid whose dense arrays would not fit in this machine's memory, before allocating:
// per cell 1 byte type + 2 bytes body, plus the line tables (3 offsets arrays of 8 bytes per line).
// The writers add nothing per cell: they stream the dense arrays row by row.
void check_memory(const Grid& g) {
  const double cells = double(g.cell_count());
  double lines = 0;
  for (int d = 0; d < 3; ++d) lines += double(g.line_count(d));
  const double need = 2 * cells + 8 * lines;  // CellStates, and the crossings of every line
  const double have = double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
  if (have > 0 && need > 0.8 * have) {
    char msg[256];
    std::snprintf(msg, sizeof msg, "a grid of %.0f cells needs about %.1f GiB for its cell arrays alone; this machine has %.1f GiB: use fewer cells",
                  cells, need / 1073741824.0, have / 1073741824.0);
    fail(ErrorKind::Usage, msg);
  }
}

// Refuses a grid whose dense output files would not fit in the free space of the output folder's
// disk (the folder itself may not exist yet: its nearest existing parent is asked).
void check_disk(const Grid& g, const std::string& dir, int bytes_per_cell) {
  if (dir.empty() || bytes_per_cell <= 0) return;
  std::filesystem::path p = std::filesystem::absolute(dir);
  std::error_code ec;
  while (!std::filesystem::exists(p, ec) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
  const auto space = std::filesystem::space(p, ec);
  if (ec) return;
  const double need = double(bytes_per_cell) * double(g.cell_count());
  if (need > double(space.available)) {
    char msg[320];
    std::snprintf(msg, sizeof msg, "the files of a grid of %lld cells need at least %.1f GiB and %s has %.1f GiB free: use fewer cells or --format ccm",
                  (long long)g.cell_count(), need / 1073741824.0, dir.c_str(), double(space.available) / 1073741824.0);
    fail(ErrorKind::Usage, msg);
  }
}

// A shift that moves a model far from the origin next to it without rounding a single
// coordinate: per axis a multiple of 2^k (2^k >= the model's extent), so that v - shift is exact
// for every vertex (Sterbenz). Models near the origin are not shifted.
Vec3 local_frame(const Vec3& lo, const Vec3& hi) {
  Vec3 c{0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    const double extent = std::max(hi[a] - lo[a], std::numeric_limits<double>::min());
    const double unit = std::exp2(std::ceil(std::log2(extent)));
    const double centre = 0.5 * (lo[a] + hi[a]);
    if (std::abs(centre) >= 4 * unit) c[a] = std::round(centre / unit) * unit;
  }
  return c;
}

// Work on items side by side (`order` says which first) whose warnings and first error are then
// reported as if the items had run one after another: report() on each in turn.
struct Outcome {
  std::vector<std::string> warnings;
  std::exception_ptr error;
  void report(const WarningSink& warn) const {
    if (warn)
      for (const auto& w : warnings) warn(w);
    if (error) std::rethrow_exception(error);
  }
};
template <class Fn>
std::vector<Outcome> side_by_side(std::size_t items, const std::vector<std::size_t>& order, Threads threads, Fn&& fn) {
  std::vector<Outcome> out(items);
  parallel_for(order.size(), threads, [&](std::size_t k) {
    Outcome& o = out[order[k]];
    try {
      fn(order[k], [&o](const std::string& w) { o.warnings.push_back(w); });
    } catch (...) {
      o.error = std::current_exception();
    }
  });
  return out;
}
std::vector<std::size_t> largest_first(std::vector<std::size_t> order, const std::function<std::size_t(std::size_t)>& size) {
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return size(a) > size(b); });
  return order;
}

std::vector<std::size_t> all_of(std::size_t n) {
  std::vector<std::size_t> v(n);
  std::iota(v.begin(), v.end(), std::size_t(0));
  return v;
}

// The topology checks of the bodies `which` side by side, the largest first (each is serial; the
// casting set's fourteen took 25 ms one after another).
std::vector<Outcome> check_topologies(std::vector<Body>& bodies, const std::vector<std::size_t>& which, std::vector<geometry::BodyCheck>& checks,
                                      Threads threads) {
  return side_by_side(bodies.size(), largest_first(which, [&](std::size_t i) { return bodies[i].mesh.triangles.size(); }), threads,
                      [&](std::size_t i, const WarningSink& warn) { checks[i] = geometry::check_topology(bodies[i], warn); });
}

// The files are read side by side, the largest first (a casting set is a dozen files).
std::vector<Body> read_bodies_on(const std::vector<std::string>& inputs, const Reporter& reporter, Threads threads) {
  if (inputs.empty()) fail(ErrorKind::Usage, "no input model given");
  std::vector<std::vector<Body>> per_file(inputs.size());
  auto file_size = [&](std::size_t i) {
    std::error_code ec;
    const auto n = std::filesystem::file_size(inputs[i], ec);
    return ec ? std::size_t(0) : std::size_t(n);
  };
  const auto outcomes = side_by_side(inputs.size(), largest_first(all_of(inputs.size()), file_size), threads, [&](std::size_t i, const WarningSink& warn) {
    for (auto& solid : io::read_welded_model(inputs[i], warn)) {
      Body b;
      b.source = solid.name.empty() ? inputs[i] : inputs[i] + " (solid '" + solid.name + "')";
      b.mesh = std::move(solid.mesh);
      per_file[i].push_back(std::move(b));
    }
  });
  std::vector<Body> bodies;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    outcomes[i].report(reporter.warning);
    for (Body& b : per_file[i]) {
      b.id = int(bodies.size()) + 1;
      bodies.push_back(std::move(b));
    }
  }
  if (bodies.size() > CellStates::kMaxBody)
    fail(ErrorKind::BadInput, bodies[CellStates::kMaxBody].source + ": body " + std::to_string(CellStates::kMaxBody + 1) + " of " +
                                  std::to_string(bodies.size()) + ": at most " + std::to_string(CellStates::kMaxBody) +
                                  " bodies (a cell's body id has 14 bits); merge solids or files");
  return bodies;
}

// Reports each body's topology outcome and then its self-intersection test (`crossings(i)`, which
// throws its error), body after body: the first error is that of the first body with one, whatever
// ran side by side.
void report_in_order(const std::vector<Outcome>& topology, const WarningSink& warn, const std::function<void(std::size_t)>& crossings) {
  for (std::size_t i = 0; i < topology.size(); ++i) {
    topology[i].report(warn);
    crossings(i);
  }
}

// One body's topology check and self-intersection test on two or more threads. The check is
// serial and may change the mesh, so the test is set up on a copy beside it, and its parts are
// claimed by each thread as it becomes free (the set-up's thread first: the check takes 6-17 ms
// against the set-up's 3-5 on the models measured); the pairs stand if the check left the
// numbering of triangles and vertices as it was (it only turned triangles round, which changes no
// intersection), and the test runs again on the checked mesh otherwise (it dropped facets or
// vertices). Reported as validate_bodies does: the check's warnings and error first.
// `union_inputs`: the body is a union's, tested near what it changed (see InputTriangles::changed).
geometry::BodyCheck check_body_beside(Body& body, const geometry::InputTriangles* union_inputs, const WarningSink& warn, Threads threads) {
  // On one thread run_beside() runs the check first, which would wait for the set-up for ever.
  if (threads.count() < 2) throw std::logic_error("check_body_beside: needs two threads");
  const TriangleMesh copy = body.mesh;
  std::vector<std::uint8_t> changed;
  std::optional<geometry::SelfIntersectionTest> test;
  std::exception_ptr set_up_error;
  std::mutex mutex;
  std::condition_variable set_up;
  bool ready = false;
  Outcome topology;
  geometry::BodyCheck check;
  run_beside(
      threads,
      [&] {
        try {
          check = geometry::check_topology(body, [&](const std::string& w) { topology.warnings.push_back(w); });
        } catch (...) {
          topology.error = std::current_exception();
        }
        std::unique_lock lock(mutex);
        set_up.wait(lock, [&] { return ready; });
        lock.unlock();
        if (!test) return;
        if (topology.error) test->cancel();
        else test->work();
      },
      [&] {
        try {
          if (union_inputs) changed = union_inputs->changed(copy);
          test.emplace(copy, union_inputs ? &changed : nullptr, 1, geometry::kSelfIntersectionPartsPerThread * std::size_t(threads.count()));
        } catch (...) {
          set_up_error = std::current_exception();
        }
        {
          std::lock_guard lock(mutex);
          ready = true;
        }
        set_up.notify_all();
        const Threads others = threads.with_count(threads.count() - 1);
        if (test) parallel_for(std::size_t(others.count()), others, [&](std::size_t) { test->work(); });
      });
  topology.report(warn);
  if (body.mesh.triangles.size() == copy.triangles.size() && body.mesh.vertices.size() == copy.vertices.size()) {
    if (set_up_error) std::rethrow_exception(set_up_error);
    geometry::check_self_intersections(body, *test);
  } else {
    if (union_inputs) changed = union_inputs->changed(body.mesh);
    geometry::check_self_intersections(body, union_inputs ? &changed : nullptr, threads);
  }
  return check;
}

// Topology and self-intersections of every body, reported as if one body were checked after the
// other (its warnings, then its first error). After a union, only the bodies it made are checked,
// their self-intersections near what it changed; the others keep their check from before it.
std::vector<geometry::BodyCheck> validate_bodies(std::vector<Body>& bodies, const WarningSink& warn,
                                                 const geometry::UnionReport* unions, Threads threads,
                                                 const std::vector<geometry::BodyCheck>& before = {}) {
  std::vector<geometry::BodyCheck> checks(bodies.size());
  std::vector<std::size_t> which;
  for (std::size_t i = 0; i < bodies.size(); ++i)
    if (!unions || unions->input_of[i] < 0) which.push_back(i);
    else checks[i] = before.at(std::size_t(unions->input_of[i]));
  if (which.size() == 1 && threads.count() > 1) {
    const std::size_t i = which.front();
    std::size_t group = 0;  // the union bodies come in the order of their groups: this one's
    for (std::size_t k = 0; k < i; ++k) group += unions && unions->input_of[k] < 0;
    checks[i] = check_body_beside(bodies[i], unions ? &unions->groups[group].input_triangles : nullptr, warn, threads);
    return checks;
  }
  std::size_t group = 0;  // the union bodies come in the order of their groups
  report_in_order(check_topologies(bodies, which, checks, threads), warn, [&](std::size_t i) {
    if (!unions) {
      geometry::check_self_intersections(bodies[i], nullptr, threads);
    } else if (unions->input_of[i] < 0) {
      const auto changed = unions->groups[group++].input_triangles.changed(bodies[i].mesh);
      geometry::check_self_intersections(bodies[i], &changed, threads);
    }
  });
  return checks;
}

// The union's bodies are checked like inputs, but what breaks them is the rounding of the exact
// union (the inputs passed): the checks give them no advice to repair a model (Body::is_union),
// this says what to do instead.
std::vector<geometry::BodyCheck> validate_union(std::vector<Body>& bodies, const WarningSink& warn, const geometry::UnionReport& unions,
                                                Threads threads, const std::vector<geometry::BodyCheck>& before) {
  try {
    return validate_bodies(bodies, warn, &unions, threads, before);
  } catch (const Error& e) {
    fail(e.kind(), std::string(e.what()) +
                       " -- this is the union's fault, not the inputs' (each passed these checks): the union or its rounding to "
                       "doubles left a defect that could not be mended where the bodies meet almost degenerately; moving one body by a "
                       "small amount (1e-6 of its size) avoids that, or --no-union meshes the bodies on their own");
  }
}

// The bodies' self-intersection tests, a body at a time from a shared queue, the largest first: a
// thread beside the union works through it, and the union's thread joins in when it has to wait
// for them (nothing left to corefine, or Nef polyhedra ahead), so that neither core idles. While
// the union's corefinements hold every core (the clusters of a contact side by side), the thread
// beside waits between the parts of its tests (see CoreClaims): three busy threads on two cores
// slowed the corefinement that the union waits for.
class SharedChecks {
 public:
  SharedChecks(const std::vector<Body>& bodies, int cores)
      : bodies_(bodies), order_(largest_first(all_of(bodies.size()), [&](std::size_t i) { return bodies[i].mesh.triangles.size(); })),
        crossing_(bodies.size()), claims_(cores) {}
  // `yield`: waits for a core between the parts of a test (the thread beside the union).
  void work(bool yield = false) {
    const std::function<void()> wait = [this] { claims_.wait_for_a_core(); };
    for (std::size_t k; (k = next_.fetch_add(1)) < order_.size();) {
      const std::size_t i = order_[k];
      try {
        geometry::SelfIntersectionTest test(bodies_[i].mesh, nullptr, 1, geometry::kSelfIntersectionPartsPerThread);
        test.work(yield ? wait : std::function<void()>());
        geometry::check_self_intersections(bodies_[i], test);
      } catch (...) {
        crossing_[i] = std::current_exception();
      }
      std::lock_guard lock(mutex_);
      if (++done_ == order_.size()) all_done_.notify_all();
    }
  }
  // Works along until every body is done; throws the error of the first body (in input order) with one.
  void finish() {
    work();
    std::unique_lock lock(mutex_);
    all_done_.wait(lock, [&] { return done_ == order_.size(); });
    for (const auto& e : crossing_)
      if (e) std::rethrow_exception(e);
  }
  // Per body, its error; complete once both threads have stopped working.
  const std::vector<std::exception_ptr>& crossing() const { return crossing_; }
  // What the union's corefinements claim while they run.
  CoreClaims& claims() { return claims_; }

 private:
  const std::vector<Body>& bodies_;
  const std::vector<std::size_t> order_;
  std::vector<std::exception_ptr> crossing_;
  std::atomic<std::size_t> next_{0};
  std::size_t done_ = 0;
  std::mutex mutex_;
  std::condition_variable all_done_;
  CoreClaims claims_;
};

// Validates several bodies and puts the union of each set that meets in its place. Topology first
// (the union takes only closed manifold meshes). With two threads and bodies whose boxes meet, the
// self-intersection tests run beside the union on the other, and the union waits for them where it
// must, helping (see SharedChecks, union_intersecting_bodies). Warnings and errors come as
// if the tests had run first: the inputs', body by body, then the union's. Casting set: the tests'
// 60-85 ms beside the union's first 100 ms (its corefinements and what comes before them).
void validate_and_unite(MeshResult& r, StageClock& clock, const Reporter& reporter, Threads threads) {
  std::vector<Outcome> topology;
  bool beside = false;
  clock.run("validate", [&] {
    r.checks.assign(r.bodies.size(), {});
    topology = check_topologies(r.bodies, all_of(r.bodies.size()), r.checks, threads);
    beside = threads.count() > 1 && std::none_of(topology.begin(), topology.end(), [](const Outcome& o) { return bool(o.error); }) &&
             geometry::any_boxes_meet(r.bodies);
    if (!beside)
      report_in_order(topology, reporter.warning, [&](std::size_t i) { geometry::check_self_intersections(r.bodies[i], nullptr, threads); });
    return 0;
  });
  clock.run("union", [&] {
    if (!beside) {
      r.unions = geometry::union_intersecting_bodies(r.bodies, reporter.warning, threads);
    } else {
      SharedChecks checks(r.bodies, threads.count());
      std::vector<std::string> warnings;
      std::exception_ptr union_error;
      const auto unite = [&] {
        try {
          r.unions = geometry::union_intersecting_bodies(r.bodies, [&](const std::string& w) { warnings.push_back(w); }, threads,
                                                         [&] { checks.finish(); }, &checks.claims());
        } catch (...) {
          union_error = std::current_exception();
        }
      };
      run_beside(threads, unite, [&] { checks.work(true); });
      report_in_order(topology, reporter.warning, [&](std::size_t i) {
        if (const auto& e = checks.crossing()[i]) std::rethrow_exception(e);
      });
      if (union_error) std::rethrow_exception(union_error);
      if (reporter.warning)
        for (const auto& w : warnings) reporter.warning(w);
    }
    // The rounded union is checked like an input (rounding must not have broken it), its
    // self-intersections only near the triangles the union cut.
    if (!r.unions.groups.empty()) r.checks = validate_union(r.bodies, reporter.warning, r.unions, threads, r.checks);
    return 0;
  });
}
}  // namespace

std::vector<Body> read_bodies(const std::vector<std::string>& inputs, const Reporter& reporter, int threads) {
  return read_bodies_on(inputs, reporter, resolve_threads(threads));
}

MeshResult mesh_bodies(std::vector<Body> bodies, const MeshSettings& settings, const Reporter& reporter) {
  MeshResult r;
  std::optional<ThreadPool> own;
  const Threads threads(r.threads = resolve_threads(settings.threads), settings.pool ? *settings.pool : own.emplace());
  const GridRequest& request = settings.grid;
  StageClock clock(r, reporter);
  r.bodies = std::move(bodies);
  for (const Body& b : r.bodies)
    if (b.id < 1 || b.id > CellStates::kMaxBody)
      fail(ErrorKind::Usage, b.source + ": body id " + std::to_string(b.id) + " outside 1-" + std::to_string(CellStates::kMaxBody));
  const bool union_follows = settings.union_bodies && r.bodies.size() > 1;
  if (union_follows) {
    validate_and_unite(r, clock, reporter, threads);
  } else {
    clock.run("validate", [&] {
      r.checks = validate_bodies(r.bodies, reporter.warning, nullptr, threads);
      return 0;
    });
  }
  for (auto& b : r.bodies) mesh::prepare_normal_signs(b.mesh, threads);
  for (const auto& c : r.checks) r.mesh_volume += c.volume;
  Vec3 lo, hi;
  model_bounds(r.bodies, lo, hi);
  r.frame = local_frame(lo, hi);
  for (auto& b : r.bodies)
    for (auto& v : b.mesh.vertices) v = v - r.frame;
  for (int a = 0; a < 3; ++a) lo[a] -= r.frame[a], hi[a] -= r.frame[a];
  GridRequest local = request;
  if (local.origin) *local.origin = *local.origin - r.frame;
  r.grid = make_grid(local, lo, hi);
  check_memory(r.grid);
  check_disk(r.grid, settings.output_dir, settings.file_bytes_per_cell);
  const Grid& g = r.grid;
  r.state = CellStates(std::size_t(g.cell_count()));  // all outer
  const auto before = geometry::predicate_counts();
  CompensatedSum fraction_volume;
  for (const auto& b : r.bodies) {
    // (body, grid) -> (crossings on every grid line)
    const auto crossings = clock.run("sections", [&] { return mesh::compute_crossings(g, b, threads); });
    // (crossings) -> (inner cells)
    const auto inside = clock.run("classify", [&] { return classify_by_lines(g, crossings, std::uint16_t(b.id), r, threads); });
    // (body, crossings) -> (cut cells: body faces and fractions)
    r.cells.push_back(clock.run("clip", [&] { return mesh::compute_body_cells(g, b, crossings, threads); }));
    auto& bc = r.cells.back();
    for (const auto& c : bc.cells) r.flagged += c.flagged && c.cut, r.exact_decision_cells += c.exact_decisions && c.cut;
    // (flagged cells) -> (their exact values)
    if (settings.exact_recompute) r.recomputed += clock.run("exact", [&] { return exact::recompute_flagged(g, b, crossings, bc, threads); });
    // (cut cells as written, verification request) -> (comparison with the exact path or Nef)
    if (settings.verify != Verify::None) {
      if (!r.verify) r.verify.emplace();
      clock.run("verify", [&] {
        if (settings.verify == Verify::Nef)
          exact::verify_nef(g, b, bc, settings.tolerance, *r.verify);
        else
          exact::verify_exact(g, b, crossings, bc, settings.tolerance, threads, *r.verify);
        return 0;
      });
    }

    fraction_volume.add(body_fraction_volume(g, crossings, r.cells.back(), inside));
  }
  const auto after = geometry::predicate_counts();
  r.exact_predicates = after.exact - before.exact;
  r.filtered_predicates = after.filtered - before.filtered;
  // Cut-cell records override the line classification; a cell cut by two bodies keeps the
  // body holding more of it.
  std::vector<double> best_vf;
  for (const auto& bc : r.cells) {
    r.candidates += bc.candidates.size();
    for (const auto& c : bc.cells) {
      const auto cell = std::size_t(c.cell);
      const CellType t = r.state.type(cell);
      if (c.cut) {
        r.max_closure = std::max(r.max_closure, c.closure);
        r.body_faces += c.face_count;
        r.state.set(cell, CellType::Cut, t != CellType::Cut || c.vf > 0 ? std::uint16_t(bc.body) : r.state.body(cell));
      } else if (t != CellType::Cut) {
        const CellType plain = c.vf > 0.5 ? CellType::Inner : CellType::Outer;
        r.state.set(cell, plain, plain == CellType::Inner ? std::uint16_t(bc.body) : 0);
      }
    }
  }
  // Counted side by side: one pass over two bytes a cell (2 GB at 10^9 cells).
  const auto rows = chunk_bounds(r.state.size(), std::size_t(1) << 22);
  std::vector<std::array<std::int64_t, 2>> counts(rows.size() - 1);
  parallel_for(counts.size(), threads, [&](std::size_t c) {
    std::int64_t cut = 0, inner = 0;  // locals: the chunks' counters share cache lines
    for (std::size_t i = rows[c]; i < rows[c + 1]; ++i) {
      cut += r.state.type(i) == CellType::Cut;
      inner += r.state.type(i) == CellType::Inner;
    }
    counts[c] = {cut, inner};
  });
  for (const auto& [cut, inner] : counts) r.cut += cut, r.inner += inner;
  r.outer = g.cell_count() - r.cut - r.inner;
  r.fraction_volume = fraction_volume.value();
  return r;
}

MeshResult run_mesher(const MeshOptions& options, const Reporter& reporter) {
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<ThreadPool> own;
  MeshSettings settings = options.settings;
  if (!settings.pool) settings.pool = &own.emplace();  // the reading's threads then mesh
  auto bodies = read_bodies_on(options.inputs, reporter, Threads(resolve_threads(settings.threads), *settings.pool));
  const double read_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  MeshResult r = mesh_bodies(std::move(bodies), settings, reporter);
  r.timings.insert(r.timings.begin(), {"read", read_seconds});
  return r;
}

}  // namespace cutcell
