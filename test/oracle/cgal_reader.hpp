#pragma once
// CGAL's OFF/OBJ/PLY polygon soup reader, as an independent check of ours on well-formed files
// (it is not safe on malformed ones, which is why the tool does not use it).
#include <cutcell/io.hpp>

namespace cutcell::oracle {
TriangleSoup read_with_cgal(const std::string& path);
}
