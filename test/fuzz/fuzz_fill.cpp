// libFuzzer target: the fill-field reader of the post-processor (raw, .vti, text rows). The first
// byte picks the format, the rest is the file; the mesh is a fixed 4 x 3 x 2 grid.
#include <cutcell/error.hpp>
#include <cutcell/fill.hpp>

#include <cstdio>
#include <cstdlib>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const cutcell::Grid grid = cutcell::grid_from({0, 0, 0}, {1, 1, 1}, {4, 3, 2});
  static const char* ext[] = {".raw", ".vti", ".txt"};
  const std::string path = "/tmp/cutcell-fuzz-" + std::to_string(::getpid()) + ext[data[0] % 3];
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data + 1, 1, size - 1, f);
    std::fclose(f);
  }
  try {
    const auto fill = cutcell::post::read_fill(path, grid, "fill");
    if (fill.size() != std::size_t(grid.cell_count())) std::abort();
    for (float v : fill)
      if (!(v >= -1e-6f && v <= 1 + 1e-6f)) std::abort();
  } catch (const cutcell::Error&) {
  }
  std::remove(path.c_str());
  return 0;
}
