// Fill fields from a solver: raw arrays, our own .vti cell arrays, or text rows.
#include <cutcell/error.hpp>
#include <cutcell/fill.hpp>
#include <cutcell/io.hpp>

#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>

namespace cutcell::post {
namespace {

void check_values(const std::vector<float>& f, const std::string& path) {
  for (std::size_t c = 0; c < f.size(); ++c)
    if (!std::isfinite(f[c]) || f[c] < -1e-6f || f[c] > 1 + 1e-6f)
      fail(ErrorKind::BadInput, path + ": fill value " + std::to_string(f[c]) + " of cell " + std::to_string(c) + " is not in [0, 1]");
}

std::string attribute(const std::string& tag, const std::string& name) {
  const auto p = tag.find(" " + name + "=\"");
  if (p == std::string::npos) return "";
  const auto b = p + name.size() + 3;
  return tag.substr(b, tag.find('"', b) - b);
}

std::vector<float> read_vti(const std::string& path, const std::string& bytes, std::uint64_t n, const std::string& name) {
  if (name.empty()) fail(ErrorKind::Usage, path + ": a .vti fill field needs --fill-array NAME");
  std::size_t pos = 0;
  while ((pos = bytes.find("<DataArray", pos)) != std::string::npos) {
    const std::string tag = bytes.substr(pos, bytes.find('>', pos) - pos);
    pos += 10;
    if (attribute(tag, "Name") != name) continue;
    const std::string type = attribute(tag, "type"), format = attribute(tag, "format");
    const std::size_t width = type == "Float32" ? 4 : type == "Float64" ? 8 : 0;
    if (!width) fail(ErrorKind::BadInput, path + ": array '" + name + "' is " + type + ", expected Float32 or Float64");
    std::vector<float> out(n);
    if (format == "appended") {
      const auto app = bytes.find("<AppendedData");
      const auto under = bytes.find('_', app);
      if (app == std::string::npos || under == std::string::npos || attribute(bytes.substr(app, bytes.find('>', app) - app), "encoding") != "raw")
        fail(ErrorKind::BadInput, path + ": only raw appended data is supported");
      const std::uint64_t off = under + 1 + std::stoull(attribute(tag, "offset"));
      std::uint64_t size = 0;
      if (off + 8 > bytes.size()) fail(ErrorKind::BadInput, path + ": truncated appended data");
      std::memcpy(&size, bytes.data() + off, 8);
      if (size != n * width || off + 8 + size > bytes.size())
        fail(ErrorKind::BadInput, path + ": array '" + name + "' has " + std::to_string(size / width) + " values, the mesh has " + std::to_string(n) + " cells");
      for (std::uint64_t c = 0; c < n; ++c) {
        if (width == 4) {
          std::memcpy(&out[c], bytes.data() + off + 8 + 4 * c, 4);
        } else {
          double d;
          std::memcpy(&d, bytes.data() + off + 8 + 8 * c, 8);
          out[c] = float(d);
        }
      }
    } else if (format == "ascii") {
      std::istringstream in(bytes.substr(bytes.find('>', pos) + 1));
      for (std::uint64_t c = 0; c < n; ++c)
        if (!(in >> out[c])) fail(ErrorKind::BadInput, path + ": array '" + name + "' has fewer values than the " + std::to_string(n) + " cells");
    } else {
      fail(ErrorKind::BadInput, path + ": array format '" + format + "' is not supported (raw appended or ascii)");
    }
    return out;
  }
  fail(ErrorKind::BadInput, path + ": no cell array named '" + name + "'");
}

std::vector<float> read_rows(const std::string& path, const std::string& text, const Grid& g) {
  std::vector<float> out(g.cell_count(), 0.0f);
  std::istringstream in(text);
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream row(line);
    std::int64_t i, j, k;
    double v;
    if (!(row >> i >> j >> k >> v)) {
      if (line.find_first_of("0123456789") == std::string::npos || line.find(':') != std::string::npos || std::isalpha(static_cast<unsigned char>(line[0])))
        continue;  // header lines
      fail(ErrorKind::BadInput, path + ":" + std::to_string(number) + ": expected 'i j k value'");
    }
    if (i < 0 || j < 0 || k < 0 || i >= g.dims[0] || j >= g.dims[1] || k >= g.dims[2])
      fail(ErrorKind::BadInput, path + ":" + std::to_string(number) + ": cell " + std::to_string(i) + "," + std::to_string(j) + "," + std::to_string(k) + " is outside the mesh");
    out[g.cell_id(i, j, k)] = float(v);
  }
  return out;
}

}  // namespace

std::vector<float> read_fill(const std::string& path, const Grid& grid, const std::string& vti_array) {
  const std::string bytes = io::read_file(path);
  const std::uint64_t n = grid.cell_count();
  std::vector<float> out;
  const std::string ext = path.size() > 4 ? path.substr(path.size() - 4) : "";
  if (ext == ".vti") {
    out = read_vti(path, bytes, n, vti_array);
  } else if (bytes.size() == 4 * n) {
    out.resize(n);
    std::memcpy(out.data(), bytes.data(), 4 * n);
  } else if (bytes.size() == 8 * n) {
    out.resize(n);
    for (std::uint64_t c = 0; c < n; ++c) {
      double d;
      std::memcpy(&d, bytes.data() + 8 * c, 8);
      out[c] = float(d);
    }
  } else if (ext == ".txt" || ext == ".dat") {
    out = read_rows(path, bytes, grid);
  } else {
    fail(ErrorKind::BadInput, path + ": " + std::to_string(bytes.size()) + " bytes fit neither float32 nor float64 for the mesh's " +
                                  std::to_string(n) + " cells (" + std::to_string(grid.dims[0]) + "x" + std::to_string(grid.dims[1]) + "x" +
                                  std::to_string(grid.dims[2]) + "); is it for another mesh?");
  }
  check_values(out, path);
  return out;
}

}  // namespace cutcell::post
