// libFuzzer target: the STL reader (binary and ASCII) and the topology checks behind it.
// Invariant mode: a file that is accepted has finite coordinates, three corners per facet,
// triangle indices in range, and for binary input exactly the facet count of its size.
#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>
#include <cutcell/io.hpp>

#include <cstdlib>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const auto solids = cutcell::io::parse_stl(bytes, "fuzz.stl", [](const std::string&) {});
    std::size_t corners = 0;
    for (const auto& s : solids) {
      if (s.corners.empty() || s.corners.size() % 3 != 0) std::abort();
      for (const auto& v : s.corners)
        for (double x : v)
          if (!std::isfinite(x)) std::abort();
      corners += s.corners.size();
      cutcell::Body body{1, "fuzz.stl", cutcell::io::weld(s, nullptr)};
      for (const auto& t : body.mesh.triangles)
        for (auto v : t)
          if (v >= body.mesh.vertices.size()) std::abort();
      try {
        cutcell::geometry::check_topology(body, nullptr);
      } catch (const cutcell::Error&) {
      }
    }
    if (size >= 84) {
      std::uint32_t n;
      std::memcpy(&n, data + 80, 4);
      if (std::uint64_t(size) == 84 + 50 * std::uint64_t(n) && corners != 3 * std::uint64_t(n)) std::abort();
    }
  } catch (const cutcell::Error&) {
    // A clear error is a correct answer.
  }
  return 0;
}
