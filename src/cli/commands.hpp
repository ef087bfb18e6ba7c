#pragma once
#include <string>
#include <vector>

namespace cutcell::cli {
// Each subcommand parses its own options and returns the process exit code.
int mesh_command(const std::vector<std::string>& args);
int fill_command(const std::vector<std::string>& args);
int asm_command(const std::vector<std::string>& args);
}  // namespace cutcell::cli
