// `cutcell fill` and `cutcell asm`: the post-processor's commands.
#include <cutcell/asm.hpp>
#include <cutcell/error.hpp>
#include <cutcell/parallel.hpp>
#include <cutcell/fill.hpp>

#include "cli/commands.hpp"
#include "cli/parse.hpp"

#include <boost/program_options.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

namespace cutcell::cli {
namespace po = boost::program_options;
namespace {

std::string fmt_e(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2e", v);
  return b;
}

int parse_axis(const std::string& s) {
  if (s == "x") return 0;
  if (s == "y") return 1;
  if (s == "z") return 2;
  fail(ErrorKind::Usage, "--axis must be x, y or z, got '" + s + "'");
}

po::variables_map parse(const std::vector<std::string>& args, const po::options_description& visible, const char* positional) {
  po::options_description all;
  all.add(visible).add_options()(positional, po::value<std::vector<std::string>>());
  po::positional_options_description pos;
  pos.add(positional, -1);
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(all).positional(pos).run(), vm);
  po::notify(vm);
  return vm;
}

}  // namespace

int fill_command(const std::vector<std::string>& args) {
  po::options_description o("cutcell fill MESH.ccm (--level Z | --sequence N) [options]\n\n"
                            "Makes fill fields without a solver: fluid below a level (exact, from the cut-cell geometry) or\n"
                            "N steps of hydrostatic bottom-up filling at a constant volume rate. Writes DIR/fill_NNNN.raw\n"
                            "(float32, i fastest: the fluid fraction of each cell's open volume, from 0001) and DIR/fill.json.\n\noptions");
  o.add_options()("help,h", "show this help")("level", po::value<std::string>(), "fluid below this height along the gravity axis")(
      "sequence", po::value<std::string>(), "N steps, step k holding k/N of the part's open volume")(
      "axis", po::value<std::string>()->default_value("z"), "gravity axis: x, y or z (fluid fills from low to high)")(
      "output,o", po::value<std::string>()->default_value("cutcell-fill"), "output folder");
  auto vm = parse(args, o, "mesh");
  if (vm.count("help")) {
    std::cout << o;
    return 0;
  }
  if (!vm.count("mesh") || vm["mesh"].as<std::vector<std::string>>().size() != 1) fail(ErrorKind::Usage, "give one MESH.ccm (try `cutcell fill --help`)");
  if (vm.count("level") == vm.count("sequence")) fail(ErrorKind::Usage, "give exactly one of --level Z and --sequence N");
  const auto mesh = io::read_ccm(vm["mesh"].as<std::vector<std::string>>()[0]);
  const int axis = parse_axis(vm["axis"].as<std::string>());
  std::vector<post::FillStep> steps;
  if (vm.count("level")) {
    steps.push_back(post::LevelFiller(mesh, axis).at_level(parse_number("level", vm["level"].as<std::string>())));
  } else {
    const double n = parse_number("sequence", vm["sequence"].as<std::string>());
    if (n < 1 || n != std::floor(n) || n > 100000) fail(ErrorKind::Usage, "--sequence must be an integer from 1 to 100000");
    steps = post::sequence_fill(mesh, axis, int(n));
  }
  const std::string dir = vm["output"].as<std::string>();
  post::write_fill(dir, mesh, axis, steps);
  std::fprintf(stderr, "cutcell: %zu fill step(s), last fluid volume %.12g at level %.9g -> %s\n", steps.size(), steps.back().fluid_volume,
               steps.back().level, dir.c_str());
  return 0;
}

int asm_command(const std::vector<std::string>& args) {
  po::options_description o("cutcell asm MESH.ccm FILL... -o DIR [options]\n\n"
                            "Actual shape mapping: turns fill fields (FILL: raw float32/float64 by size, a .vti cell array\n"
                            "with --fill-array, or text rows 'i j k value' in a .txt/.dat) into surfaces on the true part\n"
                            "shape: DIR/asm_NNNN.vtp per step (cell array `part`: 0 free surface, 1 wetted wall) and\n"
                            "DIR/asm.pvd, the time series ParaView plays.\n\noptions");
  o.add_options()("help,h", "show this help")("output,o", po::value<std::string>()->default_value("cutcell-asm"), "output folder")(
      "fill-array", po::value<std::string>()->default_value(""), "cell array name in .vti fill files")(
      "iso", po::value<std::string>()->default_value("0.5"), "fill value of the free surface")(
      "node-average", po::value<std::string>()->default_value("cells"),
      "node values: 'cells' (mean of the part cells around a node, as the paper) or 'volume' (weighted by open volume)")(
      "format", po::value<std::string>()->default_value("vtp"), "comma-separated: vtp, ply, stl")(
      "threads", po::value<std::string>()->default_value("0"), "worker threads, 0 = all cores; the output is the same for any count")(
      "check-containment", "also measure how far output points lie outside the part (a nearest body face search per point)")(
      "quiet,q", "no per-step lines");
  auto vm = parse(args, o, "files");
  if (vm.count("help")) {
    std::cout << o;
    return 0;
  }
  const auto files = vm.count("files") ? vm["files"].as<std::vector<std::string>>() : std::vector<std::string>{};
  if (files.size() < 2) fail(ErrorKind::Usage, "give MESH.ccm and at least one fill field (try `cutcell asm --help`)");
  post::AsmOptions options;
  options.check_containment = vm.count("check-containment") > 0;
  options.iso = parse_number("iso", vm["iso"].as<std::string>());
  if (!(options.iso > 0 && options.iso < 1)) fail(ErrorKind::Usage, "--iso must be between 0 and 1");
  const double threads = parse_number("threads", vm["threads"].as<std::string>());
  if (threads < 0 || threads != std::floor(threads) || threads > 1024) fail(ErrorKind::Usage, "--threads must be an integer from 0 to 1024");
  options.threads = int(threads);
  const std::string avg = vm["node-average"].as<std::string>();
  if (avg == "volume") options.average = post::NodeAverage::Volume;
  else if (avg != "cells") fail(ErrorKind::Usage, "--node-average must be 'cells' or 'volume'");
  const auto formats = parse_choices("format", vm["format"].as<std::string>(), {"vtp", "ply", "stl"});
  const auto mesh = io::read_ccm(files[0]);
  // Every fill field is read and checked before anything is written.
  std::vector<std::vector<float>> fills;
  for (std::size_t k = 1; k < files.size(); ++k) fills.push_back(post::read_fill(files[k], mesh.grid, vm["fill-array"].as<std::string>()));
  const std::string dir = vm["output"].as<std::string>();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir)) fail(ErrorKind::BadInput, dir + ": cannot create output folder");
  const HeapPad heap_pad = tune_heap_for_reuse_and_growth();
  ThreadPool pool(ready_helpers(options.threads));  // for every step
  options.pool = &pool;
  const post::ShapeMapper mapper(mesh, options);
  const post::PointWeld weld(mesh.points);
  std::vector<std::string> names;
  double total = 0;
  for (std::size_t k = 0; k < fills.size(); ++k) {
    auto surface = mapper.map(fills[k]);
    post::measure_quality(surface, mesh.grid.origin, weld);
    total += surface.seconds;
    char name[64];
    std::snprintf(name, sizeof name, "asm_%04zu", k + 1);
    names.push_back(std::string(name) + ".vtp");
    if (formats.count("vtp")) post::write_asm_vtp(dir + "/" + name + ".vtp", surface);
    if (formats.count("ply")) post::write_asm_ply(dir + "/" + name + ".ply", surface);
    if (formats.count("stl")) post::write_asm_stl(dir + "/" + name + ".stl", surface);
    if (!vm.count("quiet"))
      std::fprintf(stderr, "cutcell: step %zu: %zu polygons, enclosed volume %.9g, %zu open edges%s, %.2f ms\n", k + 1,
                   surface.polygons.size(), surface.enclosed_volume, surface.open_edges,
                   options.check_containment ? (", max outside " + fmt_e(surface.max_outside) + " cells").c_str() : "", 1e3 * surface.seconds);
  }
  post::write_pvd(dir + "/asm.pvd", names);
  std::fprintf(stderr, "cutcell: %zu step(s), %.2f ms per step -> %s/asm.pvd\n", fills.size(), 1e3 * total / double(fills.size()), dir.c_str());
  return 0;
}

}  // namespace cutcell::cli
