// libFuzzer target: the mesh.ccm reader (through a file, as cutcell asm reads it).
#include <cutcell/ccm.hpp>
#include <cutcell/error.hpp>

#include <cstdio>
#include <cstdlib>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/cutcell-fuzz-" + std::to_string(::getpid()) + ".ccm";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    const auto m = cutcell::io::read_ccm(path);
    for (const auto& r : m.records)
      if (r.cell < 0 || r.cell >= m.grid.cell_count() || r.first_face + r.face_count > m.faces.size()) std::abort();
    for (const auto& f : m.faces)
      if (f.first_point + f.point_count > m.points.size()) std::abort();
  } catch (const cutcell::Error&) {
  }
  return 0;
}
