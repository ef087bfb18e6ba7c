#include <cutcell/error.hpp>
#include <cutcell/parallel.hpp>
#include <cutcell/mesher.hpp>
#include <cutcell/writers.hpp>

#include "cli/commands.hpp"
#include "cli/parse.hpp"

#include <boost/program_options.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <thread>

namespace cutcell::cli {
namespace po = boost::program_options;
namespace {

void set_formats(const std::string& text, io::OutputOptions& out) {
  const auto f = parse_choices("format", text, {"cells", "vti", "vtp", "ccm"});
  out.cells_txt = f.count("cells") > 0;
  out.grid_vti = f.count("vti") > 0;
  out.surface_vtp = f.count("vtp") > 0;
  out.mesh_ccm = f.count("ccm") > 0;
}

po::options_description mesh_options() {
  po::options_description o("cutcell mesh [options] INPUT...\n\n"
                            "Meshes closed surface models (STL ASCII/binary, OFF, OBJ, PLY) into a uniform Cartesian\n"
                            "cut-cell grid. Each input file is a body with a 1-based id (the `stl` column of cells.txt).\n\n"
                            "options");
  o.add_options()
      ("help,h", "show this help")
      ("cells", po::value<std::string>(), "about N cubic cells around the model, padded by at least one cell per side")
      ("dx", po::value<std::string>(), "cubic cell size H (instead of --cells)")
      ("origin", po::value<std::string>(), "grid origin X,Y,Z (with --dx); default: grid centred on the model")
      ("dims", po::value<std::string>(), "cells per axis NX,NY,NZ (with --dx); default: enough to cover the model plus padding")
      ("output,o", po::value<std::string>()->default_value("cutcell-out"), "output folder (created if missing)")
      ("precision", po::value<std::string>()->default_value("6"), "digits after the decimal point in cells.txt")
      ("format", po::value<std::string>()->default_value("cells,vti,vtp,ccm"),
       "files to write, comma-separated: cells (cells.txt), vti (grid.vti, 59 bytes a cell), vtp (surface.vtp), "
       "ccm (mesh.ccm, 3 bytes a cell); summary.json is always written")
      ("threads", po::value<std::string>()->default_value("0"), "worker threads, 0 = all cores; results are identical for any count")
      ("no-union", "mesh each body on its own even where bodies overlap (one cells.txt row per body and cell)")
      ("verify-exact", po::value<std::string>()->implicit_value("exact"),
       "compare every cut cell of the fast path with the exact path (=exact, the default) or with a CGAL Nef polyhedron\n"
       "intersection of the cell box and the solid (=nef: slow, for small models); exit code 3 if any value deviates")
      ("tolerance", po::value<std::string>()->default_value("1e-9"), "largest deviation --verify-exact accepts")
      ("no-exact-recompute", "keep the fast path's values in the cells it flags instead of recomputing them exactly")
      ("quiet,q", "no progress messages (warnings and errors are still printed)");
  return o;
}

std::int64_t parse_integer(const std::string& option, const std::string& text, std::int64_t min) {
  const double v = parse_numbers(option, text, 1)[0];
  if (v != std::floor(v) || v < double(min) || v > 9e15)
    fail(ErrorKind::Usage, "--" + option + " must be an integer >= " + std::to_string(min) + ", got '" + text + "'");
  return std::int64_t(v);
}

}  // namespace

int mesh_command(const std::vector<std::string>& args) {
  po::options_description visible = mesh_options();
  po::options_description all;
  all.add(visible).add_options()("input", po::value<std::vector<std::string>>());
  po::positional_options_description pos;
  pos.add("input", -1);
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(all).positional(pos).run(), vm);
  po::notify(vm);
  if (vm.count("help")) {
    std::cout << visible
              << "\noutputs in the folder: cells.txt (the paper's fig. 10 table of cut cells), grid.vti (cell types and\n"
                 "fractions for ParaView), surface.vtp (the clipped body faces), mesh.ccm (binary grid data for\n"
                 "`cutcell asm`), summary.json (grid, counts, volumes, timings). Formats: README.md.\n";
    return 0;
  }
  if (!vm.count("input")) fail(ErrorKind::Usage, "no input model given (try `cutcell mesh --help`)");
  MeshOptions options;
  options.inputs = vm["input"].as<std::vector<std::string>>();
  GridRequest& grid = options.settings.grid;
  if (vm.count("cells")) grid.cells = parse_integer("cells", vm["cells"].as<std::string>(), 1);
  if (vm.count("dx")) grid.dx = parse_numbers("dx", vm["dx"].as<std::string>(), 1)[0];
  if (vm.count("origin")) {
    auto v = parse_numbers("origin", vm["origin"].as<std::string>(), 3);
    grid.origin = Vec3{v[0], v[1], v[2]};
  }
  if (vm.count("dims")) {
    auto v = parse_numbers("dims", vm["dims"].as<std::string>(), 3);
    std::array<std::int64_t, 3> d{};
    for (int a = 0; a < 3; ++a) {
      if (v[a] != std::floor(v[a]) || v[a] < 1) fail(ErrorKind::Usage, "--dims takes three positive integers");
      d[a] = std::int64_t(v[a]);
    }
    grid.dims = d;
  }
  options.settings.threads = int(parse_integer("threads", vm["threads"].as<std::string>(), 0));
  options.settings.union_bodies = vm.count("no-union") == 0;
  options.settings.exact_recompute = vm.count("no-exact-recompute") == 0;
  if (vm.count("verify-exact")) {
    const std::string how = vm["verify-exact"].as<std::string>();
    if (how == "exact") options.settings.verify = Verify::Exact;
    else if (how == "nef") options.settings.verify = Verify::Nef;
    else fail(ErrorKind::Usage, "--verify-exact takes 'exact' or 'nef', got '" + how + "'");
  }
  options.settings.tolerance = parse_numbers("tolerance", vm["tolerance"].as<std::string>(), 1)[0];
  if (!(options.settings.tolerance >= 0)) fail(ErrorKind::Usage, "--tolerance must not be negative");
  io::OutputOptions out;
  out.dir = vm["output"].as<std::string>();
  out.precision = int(parse_integer("precision", vm["precision"].as<std::string>(), 1));
  if (out.precision > 17) fail(ErrorKind::Usage, "--precision must be between 1 and 17");
  set_formats(vm["format"].as<std::string>(), out);
  options.settings.output_dir = out.dir;
  options.settings.file_bytes_per_cell = (out.grid_vti ? 59 : 0) + (out.mesh_ccm ? 3 : 0);
  const bool quiet = vm.count("quiet") > 0;

  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  Reporter reporter;
  reporter.warning = [](const std::string& w) { std::cerr << "cutcell: warning: " << w << "\n"; };
  // Quick runs stay silent; once a run has taken a second, each stage says when it starts.
  if (!quiet)
    reporter.progress = [&](const std::string& stage) {
      if (elapsed() >= 1.0) std::fprintf(stderr, "cutcell: [%7.2f s] %s\n", elapsed(), stage.c_str());
    };
  const HeapPad heap_pad = tune_heap_for_reuse_and_growth();
  ThreadPool pool(ready_helpers(options.settings.threads));  // for reading, meshing and writing
  options.settings.pool = out.pool = &pool;
  MeshResult result = run_mesher(options, reporter);
  if (reporter.progress) reporter.progress("write");
  out.total_seconds = elapsed();
  out.threads = result.threads;  // resolved: 0 would write the files one after another
  io::write_outputs(result, out);
  const double rel = (result.fraction_volume - result.mesh_volume) / result.mesh_volume;
  std::fprintf(stderr, "cutcell: %lld cells (%lld x %lld x %lld), %lld cut, %lld inner; volume: fractions %.12g vs mesh %.12g (rel. diff %.2e); %.2f s -> %s\n",
               (long long)result.grid.cell_count(), (long long)result.grid.dims[0], (long long)result.grid.dims[1],
               (long long)result.grid.dims[2], (long long)result.cut, (long long)result.inner, result.fraction_volume,
               result.mesh_volume, rel, elapsed(), out.dir.c_str());
  if (result.verify) {
    const auto& v = *result.verify;
    std::fprintf(stderr, "cutcell: verify-exact (%s): %zu cut cells, largest deviation vf %.3e, af %.3e; %zu value(s) over %.1e; %.2f s\n",
                 v.method.c_str(), v.cells, v.max_vf, v.max_af, v.over_tolerance.size(), options.settings.tolerance, v.seconds);
    for (std::size_t k = 0; k < std::min<std::size_t>(v.over_tolerance.size(), 20); ++k) {
      const auto& d = v.over_tolerance[k];
      const auto idx = result.grid.cell_index(d.cell);
      std::fprintf(stderr, "cutcell:   cell %lld %lld %lld body %d %s fast %.17g exact %.17g\n", (long long)idx[0], (long long)idx[1],
                   (long long)idx[2], d.body, d.quantity.c_str(), d.fast, d.exact);
    }
    if (!v.over_tolerance.empty()) return int(ErrorKind::Geometry);
  }
  return 0;
}

}  // namespace cutcell::cli
