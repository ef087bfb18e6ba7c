// Fill fields from a solver: raw arrays, our own .vti cell arrays, or text rows.
#include <cutcell/error.hpp>
#include <cutcell/fill.hpp>
#include <cutcell/io.hpp>

#include <algorithm>
#include <charconv>
#include <string_view>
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

// Base64 as VTK writes it (standard alphabet, '=' padding), up to the first character that is not
// base64: what follows (the next array, the closing tag) is not data, and too little data is
// caught by the size check after.
std::string decode_base64(std::string_view text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  out.reserve(text.size() / 4 * 3);
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=' || std::isspace(static_cast<unsigned char>(c))) continue;
    const int v = value(c);
    if (v < 0) break;
    acc = (acc << 6) | std::uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(char((acc >> bits) & 0xFF));
    }
  }
  return out;
}

std::uint64_t parse_offset(const std::string& text, const std::string& path) {
  std::uint64_t v = 0;
  auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || p != text.data() + text.size()) fail(ErrorKind::BadInput, path + ": bad DataArray offset '" + text + "'");
  return v;
}

// The values of one array from its bytes: a block header (the byte count, 4 or 8 bytes as the
// file's header_type says) and the data.
void unpack(std::string_view block, std::size_t header, std::size_t width, std::vector<float>& out, const std::string& path,
            const std::string& name) {
  if (block.size() < header) fail(ErrorKind::BadInput, path + ": truncated data of array '" + name + "'");
  std::uint64_t size = 0;
  std::memcpy(&size, block.data(), header);  // little-endian, checked by the caller
  if (size != out.size() * width || block.size() - header < size)
    fail(ErrorKind::BadInput, path + ": array '" + name + "' has " + std::to_string(std::min<std::uint64_t>(size, block.size() - header) / width) +
                                  " values, the mesh has " + std::to_string(out.size()) + " cells");
  const char* data = block.data() + header;
  for (std::size_t c = 0; c < out.size(); ++c) {
    if (width == 4) {
      std::memcpy(&out[c], data + 4 * c, 4);
    } else {
      double d;
      std::memcpy(&d, data + 8 * c, 8);
      out[c] = float(d);
    }
  }
}

// A cell array of a VTK XML ImageData file, in any uncompressed form VTK and ParaView write:
// ascii, inline base64 ("binary"), appended raw or appended base64.
std::vector<float> read_vti(const std::string& path, const std::string& bytes, std::uint64_t n, const std::string& name) {
  if (name.empty()) fail(ErrorKind::Usage, path + ": a .vti fill field needs --fill-array NAME");
  const auto file_tag_at = bytes.find("<VTKFile");
  if (file_tag_at == std::string::npos) fail(ErrorKind::BadInput, path + ": not a VTK XML file (no <VTKFile>)");
  const std::string file_tag = bytes.substr(file_tag_at, bytes.find('>', file_tag_at) - file_tag_at);
  if (attribute(file_tag, "byte_order") == "BigEndian") fail(ErrorKind::BadInput, path + ": big-endian VTK files are not supported");
  if (!attribute(file_tag, "compressor").empty())
    fail(ErrorKind::BadInput, path + ": compressed arrays (" + attribute(file_tag, "compressor") + ") are not supported; save the file without compression");
  const std::size_t header = attribute(file_tag, "header_type") == "UInt64" ? 8 : 4;
  std::size_t pos = 0;
  while ((pos = bytes.find("<DataArray", pos)) != std::string::npos) {
    const auto tag_end = bytes.find('>', pos);
    if (tag_end == std::string::npos) break;
    const std::string tag = bytes.substr(pos, tag_end - pos);
    pos += 10;
    if (attribute(tag, "Name") != name) continue;
    const std::string type = attribute(tag, "type"), format = attribute(tag, "format");
    const std::size_t width = type == "Float32" ? 4 : type == "Float64" ? 8 : 0;
    if (!width) fail(ErrorKind::BadInput, path + ": array '" + name + "' is " + type + ", expected Float32 or Float64");
    std::vector<float> out(n);
    if (format == "appended") {
      const auto app = bytes.find("<AppendedData");
      const auto under = app == std::string::npos ? app : bytes.find('_', app);
      if (under == std::string::npos) fail(ErrorKind::BadInput, path + ": appended array without an <AppendedData> section");
      const std::string encoding = attribute(bytes.substr(app, bytes.find('>', app) - app), "encoding");
      const std::uint64_t off = parse_offset(attribute(tag, "offset"), path);
      if (off > bytes.size() - under - 1) fail(ErrorKind::BadInput, path + ": array '" + name + "' starts past the end of the file");
      const std::string_view rest = std::string_view(bytes).substr(under + 1 + off);
      if (encoding == "raw") {
        unpack(rest, header, width, out, path, name);
      } else if (encoding == "base64") {
        // The header and the data are encoded separately: first the header's own base64 group.
        const std::size_t header_chars = (header + 2) / 3 * 4;
        if (rest.size() < header_chars) fail(ErrorKind::BadInput, path + ": truncated data of array '" + name + "'");
        std::string block = decode_base64(rest.substr(0, header_chars));
        std::uint64_t size = 0;
        std::memcpy(&size, block.data(), header);
        const std::uint64_t data_chars = std::min<std::uint64_t>(size, rest.size()) / 3 * 4 + 4;
        block += decode_base64(rest.substr(header_chars, data_chars));
        unpack(block, header, width, out, path, name);
      } else {
        fail(ErrorKind::BadInput, path + ": appended data encoding '" + encoding + "' is not supported (raw or base64)");
      }
    } else if (format == "binary") {
      // Inline base64: header and data encoded separately, as for appended base64.
      const auto end = bytes.find('<', tag_end);
      const std::string_view text = std::string_view(bytes).substr(tag_end + 1, end == std::string::npos ? std::string::npos : end - tag_end - 1);
      const auto first = text.find_first_not_of(" \t\r\n");
      const std::string_view body = first == std::string_view::npos ? std::string_view() : text.substr(first);
      const std::size_t header_chars = (header + 2) / 3 * 4;
      if (body.size() < header_chars) fail(ErrorKind::BadInput, path + ": truncated data of array '" + name + "'");
      std::string block = decode_base64(body.substr(0, header_chars)) + decode_base64(body.substr(header_chars));
      unpack(block, header, width, out, path, name);
    } else if (format == "ascii") {
      std::istringstream in(bytes.substr(tag_end + 1));
      for (std::uint64_t c = 0; c < n; ++c)
        if (!(in >> out[c])) fail(ErrorKind::BadInput, path + ": array '" + name + "' has fewer values than the " + std::to_string(n) + " cells");
    } else {
      fail(ErrorKind::BadInput, path + ": array format '" + format + "' is not supported (ascii, binary or appended)");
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
