// cutcell: parse the subcommand, run it, map errors to exit codes (STYLE.md: keep main small).
#include <cutcell/error.hpp>

#include "cli/commands.hpp"

#include <boost/program_options/errors.hpp>

#include <iostream>
#include <string>
#include <vector>

namespace {
constexpr const char* kUsage =
    "usage: cutcell <command> [options]\n"
    "\n"
    "Cut-cell pre-processor for casting and CFD solvers.\n"
    "\n"
    "commands:\n"
    "  mesh     closed STL/OFF/OBJ/PLY models -> cut-cell grid (cells.txt, grid.vti, surface.vtp,\n"
    "           mesh.ccm, summary.json); see `cutcell mesh --help`\n"
    "  fill     fill fields without a solver: fluid below a level, or a bottom-up filling sequence\n"
    "  asm      actual shape mapping: fill fields -> free surface and wetted wall on the true shape\n"
    "\n"
    "exit codes: 0 success, 1 usage, 2 bad input, 3 geometry the method cannot handle, 4 internal error\n";
}

int main(int argc, char** argv) {
  cutcell::cli::restart_with_huge_page_heap(argv);
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return args.empty() ? 1 : 0;
  }
  if (args[0] == "--version") {
    std::cout << "cutcell 0.1.0\n";
    return 0;
  }
  const std::string command = args[0];
  args.erase(args.begin());
  try {
    if (command == "mesh") return cutcell::cli::mesh_command(args);
    if (command == "fill") return cutcell::cli::fill_command(args);
    if (command == "asm") return cutcell::cli::asm_command(args);
    std::cerr << "cutcell: unknown command '" << command << "' (try `cutcell --help`)\n";
    return 1;
  } catch (const cutcell::Error& e) {
    std::cerr << "cutcell: error: " << e.what() << "\n";
    return int(e.kind());
  } catch (const boost::program_options::error& e) {
    std::cerr << "cutcell: error: " << e.what() << " (try `cutcell " << command << " --help`)\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "cutcell: error: out of memory; use a coarser grid\n";
    return 4;
  } catch (const std::exception& e) {
    std::cerr << "cutcell: internal error: " << e.what() << "\n";
    return 4;
  }
}
