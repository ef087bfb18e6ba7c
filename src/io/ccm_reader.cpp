#include <cutcell/ccm.hpp>
#include <cutcell/error.hpp>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <vector>

namespace cutcell::io {
namespace {

class Reader {
 public:
  Reader(std::string path) : path_(std::move(path)), in_(path_, std::ios::binary) {
    if (!in_) fail(ErrorKind::BadInput, path_ + ": cannot open file");
    in_.seekg(0, std::ios::end);
    size_ = std::uint64_t(in_.tellg());
    in_.seekg(0);
  }
  template <class T>
  T get() {
    T v;
    bytes(&v, sizeof v);
    return v;
  }
  void bytes(void* p, std::uint64_t n) {
    if (pos_ + n > size_) fail(ErrorKind::BadInput, path_ + ": truncated mesh.ccm (needs more than " + std::to_string(size_) + " bytes)");
    in_.read(static_cast<char*>(p), std::streamsize(n));
    pos_ += n;
  }
  void need(std::uint64_t n, const char* what) const {
    if (n > size_ - pos_) fail(ErrorKind::BadInput, path_ + ": truncated mesh.ccm (" + what + " do not fit in the file)");
  }
  std::uint64_t remaining() const { return size_ - pos_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ifstream in_;
  std::uint64_t size_ = 0, pos_ = 0;
};

// A value at `at` (the file's byte order, as written), and `at` moved past it.
template <class T>
T take(const char*& at) {
  T v;
  std::memcpy(&v, at, sizeof v);
  at += sizeof v;
  return v;
}

}  // namespace

std::vector<double> CcmMesh::open_fraction() const {
  std::vector<double> f(type.size());
  for (std::size_t c = 0; c < type.size(); ++c) f[c] = type[c] == 2 ? 1.0 : 0.0;
  for (const auto& r : records)
    if (type[r.cell] == 1) f[r.cell] = 0;
  for (const auto& r : records)
    if (type[r.cell] == 1) f[r.cell] += r.vf;
  return f;
}

CcmMesh read_ccm(const std::string& path) {
  Reader in(path);
  char magic[8];
  in.bytes(magic, 8);
  if (std::memcmp(magic, "CUTCELL1", 8) != 0) fail(ErrorKind::BadInput, path + ": not a mesh.ccm file (bad magic)");
  CcmMesh m;
  const auto version = in.get<std::uint32_t>();
  if (version != 1) fail(ErrorKind::BadInput, path + ": mesh.ccm version " + std::to_string(version) + " is not supported (1 is)");
  m.bodies = in.get<std::uint32_t>();
  Vec3 origin, spacing;
  std::array<std::int64_t, 3> dims;
  for (double& v : origin) v = in.get<double>();
  for (double& v : spacing) v = in.get<double>();
  for (auto& v : dims) v = in.get<std::int64_t>();
  for (int a = 0; a < 3; ++a)
    if (dims[a] < 1 || dims[a] > (1 << 24) || !(spacing[a] > 0) || !std::isfinite(spacing[a]) || !std::isfinite(origin[a]))
      fail(ErrorKind::BadInput, path + ": corrupt grid header");
  // The cell arrays alone need 3 bytes a cell: a count the file cannot hold is corrupt (and is
  // checked before anything is allocated or multiplied in 64 bits).
  if (double(dims[0]) * double(dims[1]) * double(dims[2]) * 3 > double(in.remaining()))
    fail(ErrorKind::BadInput, path + ": truncated mesh.ccm (the grid's cell arrays do not fit in the file)");
  m.grid = grid_from(origin, spacing, dims);
  const auto nrec = in.get<std::uint64_t>(), nfaces = in.get<std::uint64_t>(), npoints = in.get<std::uint64_t>();
  const std::uint64_t n = std::uint64_t(m.grid.cell_count());
  in.need(3 * n, "cell arrays");
  m.type.resize(n);
  m.body.resize(n);
  in.bytes(m.type.data(), n);
  in.bytes(m.body.data(), 2 * n);
  // Each count is bounded by the bytes left before it is multiplied, so that no product or sum
  // of counts can wrap in 64 bits (a wrapped sum once matched the file size).
  const std::uint64_t left = in.remaining();
  if (nrec > left / 88 || nfaces > left / 48 || npoints > left / 24 ||
      left != nrec * 88 + nfaces * 48 + npoints * 24)
    fail(ErrorKind::BadInput, path + ": mesh.ccm size does not match its counts (" + std::to_string(nrec) + " records, " +
                                  std::to_string(nfaces) + " body faces, " + std::to_string(npoints) + " points in " +
                                  std::to_string(left) + " bytes)");
  // Each section is read whole and decoded from memory: a stream read per value took 0.1 s for
  // the 29 MB of the casting set at 129,500 cells.
  std::vector<char> block(std::size_t(std::max(nrec * 88, nfaces * 48)));
  in.bytes(block.data(), nrec * 88);
  m.records.resize(nrec);
  for (std::uint64_t k = 0; k < nrec; ++k) {
    const char* at = block.data() + 88 * k;
    auto& r = m.records[k];
    r.cell = take<std::int64_t>(at);
    r.body = take<std::uint32_t>(at);
    r.flags = take<std::uint32_t>(at);
    r.vf = take<double>(at);
    for (double& a : r.af) a = take<double>(at);
    r.first_face = take<std::uint64_t>(at);
    r.face_count = take<std::uint32_t>(at);
    if (r.cell < 0 || std::uint64_t(r.cell) >= n || r.first_face > nfaces || r.face_count > nfaces - r.first_face)
      fail(ErrorKind::BadInput, path + ": corrupt record for cell " + std::to_string(r.cell));
  }
  in.bytes(block.data(), nfaces * 48);
  m.faces.resize(nfaces);
  for (std::uint64_t k = 0; k < nfaces; ++k) {
    const char* at = block.data() + 48 * k;
    auto& f = m.faces[k];
    f.body = take<std::uint32_t>(at);
    f.facet = take<std::uint32_t>(at);
    f.first_point = take<std::uint64_t>(at);
    f.point_count = take<std::uint32_t>(at);
    at += 4;  // padding
    for (double& v : f.vector_area) v = take<double>(at);
    if (f.first_point > npoints || f.point_count > npoints - f.first_point || f.point_count < 3) fail(ErrorKind::BadInput, path + ": corrupt body face");
  }
  static_assert(sizeof(Vec3) == 24, "points are read as three doubles each");
  m.points.resize(npoints);
  in.bytes(m.points.data(), 24 * npoints);
  return m;
}

}  // namespace cutcell::io
