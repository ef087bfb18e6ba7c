#pragma once
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace cutcell::cli {
// Each subcommand parses its own options and returns the process exit code.
int mesh_command(const std::vector<std::string>& args);
int fill_command(const std::vector<std::string>& args);
int asm_command(const std::vector<std::string>& args);

// Keeps freed memory in malloc's heap for the next allocations instead of giving it back to the
// kernel, has the heaps grow 64 MiB at a time, and has the main heap's blocks start on a huge page
// (src/cli/large_pages.cpp says why): for commands whose stages or steps allocate again what the
// previous one freed (`mesh`, `asm`). The pad that skips the heap's first part is kept while the
// command runs (none where no pad was needed).
using HeapPad = std::unique_ptr<void, decltype(&std::free)>;
[[nodiscard]] HeapPad tune_heap_for_reuse_and_growth();

// Starts the process again with glibc's huge-page heaps switched on, unless they are set either
// way already (src/cli/large_pages.cpp says why); returns only when no restart happened.
void restart_with_huge_page_heap(char** argv);
}  // namespace cutcell::cli
