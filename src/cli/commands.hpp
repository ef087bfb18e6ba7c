#pragma once
#include <string>
#include <vector>

namespace cutcell::cli {
// Each subcommand parses its own options and returns the process exit code.
int mesh_command(const std::vector<std::string>& args);
int fill_command(const std::vector<std::string>& args);
int asm_command(const std::vector<std::string>& args);

// Keeps freed memory in malloc's heap for the next allocations instead of giving it back to the
// kernel (src/cli/large_pages.cpp says why); for commands that repeat the same work per step.
void reuse_freed_memory();
}  // namespace cutcell::cli
