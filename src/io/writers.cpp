#include <cutcell/error.hpp>
#include <cutcell/parallel.hpp>
#include <cutcell/writers.hpp>

#include "io/atomic_file.hpp"
#include "io/sink.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <span>

#include <sys/resource.h>

namespace cutcell::io {
namespace fs = std::filesystem;
namespace {

// A record of one body in one cell, in (cell, body) order across bodies.
struct RecordRef {
  CellId cell;
  std::size_t body_index;
  const mesh::CutCell* rec;
};

std::vector<RecordRef> records_in_cell_order(const MeshResult& r) {
  std::vector<RecordRef> refs;
  for (std::size_t b = 0; b < r.cells.size(); ++b)
    for (const auto& c : r.cells[b].cells) refs.push_back({c.cell, b, &c});
  std::stable_sort(refs.begin(), refs.end(), [](const RecordRef& x, const RecordRef& y) { return x.cell < y.cell; });
  return refs;
}

std::string full(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// One text row built with to_chars: ostream's operator<< per number made cells.txt a third of
// the time of all files at 16 million cells. Fractions are within [0, 1] up to rounding, so
// a number takes at most 4 + precision characters; the line has room for far more.
class TextLine {
 public:
  template <class Int>
  TextLine& integer(Int v) {
    p_ = std::to_chars(p_, end(), v).ptr;
    return *this;
  }
  TextLine& fixed(double v, int precision) {
    auto [p, ec] = std::to_chars(p_, end(), v, std::chars_format::fixed, precision);
    if (ec != std::errc()) fail(ErrorKind::Internal, "cells.txt: a fraction out of range: " + full(v));
    p_ = p;
    return *this;
  }
  TextLine& put(char c) {
    *p_++ = c;
    return *this;
  }
  void write_to(Sink& s) {
    s.bytes(buf_, std::size_t(p_ - buf_));
    p_ = buf_;
  }

 private:
  char* end() { return buf_ + sizeof buf_ - 1; }  // one left for the newline
  char buf_[1024];
  char* p_ = buf_;
};

void write_cells_txt(const MeshResult& r, const std::vector<RecordRef>& refs, int precision, std::ostream& o) {
  const Grid& g = r.grid;
  const Vec3 origin = g.origin + r.frame;
  o << "coordinate : " << full(origin[0]) << " " << full(origin[1]) << " " << full(origin[2]) << "\n";
  o << "Number of Voxel information : " << g.dims[0] << " " << g.dims[1] << " " << g.dims[2] << "\n";
  o << "Size of Voxel : " << full(g.spacing[0]) << " " << full(g.spacing[1]) << " " << full(g.spacing[2]) << "\n";
  o << "Number of Cast Voxel : " << (r.inner + r.cut) << "\n";
  o << "i j k stl a_xm a_xp a_ym a_yp a_zm a_zp vol\n";
  Sink sink(o);
  TextLine line;
  for (const auto& ref : refs) {
    if (r.state.type(std::size_t(ref.cell)) != CellType::Cut || !ref.rec->cut) continue;
    const auto idx = g.cell_index(ref.cell);
    line.integer(idx[0]).put(' ').integer(idx[1]).put(' ').integer(idx[2]).put(' ').integer(r.cells[ref.body_index].body);
    for (double a : ref.rec->af) line.put(' ').fixed(a, precision);
    line.put(' ').fixed(ref.rec->vf, precision).put('\n').write_to(sink);
  }
  sink.flush();
}

// VTK XML with one appended raw block; `arrays` know their byte sizes before writing.
struct AppendedArray {
  std::string xml;                       // DataArray element without offset
  std::uint64_t bytes;                   // payload size
  std::function<void(Sink&)> write;
};

std::string offsets_into(std::vector<AppendedArray>& arrays, std::vector<std::string>& elements) {
  std::uint64_t offset = 0;
  for (auto& a : arrays) {
    elements.push_back(a.xml + " format=\"appended\" offset=\"" + std::to_string(offset) + "\"/>\n");
    offset += 8 + a.bytes;
  }
  return {};
}

void write_appended(std::ostream& o, std::vector<AppendedArray>& arrays) {
  o << "  <AppendedData encoding=\"raw\">\n   _";
  {
    Sink sink(o);
    for (auto& a : arrays) {
      put(sink, a.bytes);
      a.write(sink);
    }
    sink.flush();
  }
  o << "\n  </AppendedData>\n</VTKFile>\n";
}

// Calls fn(first cell of the row, j, k) for every row of cells along x, in file order: whole rows
// let the writers find neighbours without dividing cell ids.
template <class Fn>
void for_each_row(const Grid& g, Fn&& fn) {
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j) fn(std::uint64_t(g.cell_id(0, j, k)), j, k);
}

// The records (cells in increasing order) of one row of cells after another, for rows visited in
// increasing order: a cursor that only moves forward, so the dense arrays need no per-cell index.
class RowRecords {
 public:
  explicit RowRecords(const std::vector<CellFractions>& merged) : m_(merged) {}
  std::span<const CellFractions> of(std::uint64_t first, std::uint64_t count) {
    while (pos_ < m_.size() && std::uint64_t(m_[pos_].cell) < first) ++pos_;
    std::size_t end = pos_;
    while (end < m_.size() && std::uint64_t(m_[end].cell) < first + count) ++end;
    return {m_.data() + pos_, end - pos_};
  }

 private:
  const std::vector<CellFractions>& m_;
  std::size_t pos_ = 0;
};

// Volume fractions of row (j, k), first cell c0: a record's value, else 1 inside and 0 outside.
void volume_fractions_of_row(const MeshResult& r, RowRecords& records, std::uint64_t c0, std::vector<double>& row) {
  for (std::size_t i = 0; i < row.size(); ++i) row[i] = r.state.type(c0 + i) == CellType::Inner ? 1.0 : 0.0;
  for (const auto& rec : records.of(c0, row.size())) row[rec.cell - c0] = rec.vf;
}

// Cursors over the records of a row and of its four neighbour rows (y-, y+, z-, z+).
struct NeighbourRows {
  explicit NeighbourRows(const std::vector<CellFractions>& m) : own(m), ym(m), yp(m), zm(m), zp(m) {}
  RowRecords own, ym, yp, zm, zp;
};

// The six area fractions (x-, x+, y-, y+, z-, z+) of row (j, k): a record's own values; a cell
// without one takes, per face, the value of the record on its other side (a shared face has one
// value), else the voxel rule (open between two inner cells, closed otherwise and at the walls).
void area_fractions_of_row(const MeshResult& r, NeighbourRows& rows, std::uint64_t c0, std::int64_t j, std::int64_t k,
                           std::vector<std::array<double, 6>>& row) {
  const Grid& g = r.grid;
  const std::uint64_t nx = row.size(), plane = nx * std::uint64_t(g.dims[1]);
  const bool ym = j > 0, yp = j + 1 < g.dims[1], zm = k > 0, zp = k + 1 < g.dims[2];
  auto inner = [&](std::uint64_t c) { return r.state.type(c) == CellType::Inner; };
  // A cell outside has every voxel face closed, whatever its neighbours: no need to look at them.
  const bool outside_closed = mesh::voxel_face_fraction(false, true) == 0 && mesh::voxel_face_fraction(false, false) == 0;
  for (std::uint64_t i = 0; i < nx; ++i) {
    const std::uint64_t c = c0 + i;
    auto& af = row[i];
    const bool in = inner(c);
    if (!in && outside_closed) {
      af = {};
      continue;
    }
    auto face = [&](bool exists, std::uint64_t nc) { return exists ? mesh::voxel_face_fraction(in, inner(nc)) : 0.0; };
    af = {face(i > 0, c - 1), face(i + 1 < nx, c + 1), face(ym, c - nx), face(yp, c + nx), face(zm, c - plane), face(zp, c + plane)};
  }
  const auto own = rows.own.of(c0, nx);
  for (const auto& rec : own) {
    const std::uint64_t i = rec.cell - c0;
    if (i > 0) row[i - 1][1] = rec.af[0];
    if (i + 1 < nx) row[i + 1][0] = rec.af[1];
  }
  if (ym) for (const auto& rec : rows.ym.of(c0 - nx, nx)) row[rec.cell - (c0 - nx)][2] = rec.af[3];
  if (yp) for (const auto& rec : rows.yp.of(c0 + nx, nx)) row[rec.cell - (c0 + nx)][3] = rec.af[2];
  if (zm) for (const auto& rec : rows.zm.of(c0 - plane, nx)) row[rec.cell - (c0 - plane)][4] = rec.af[5];
  if (zp) for (const auto& rec : rows.zp.of(c0 + plane, nx)) row[rec.cell - (c0 + plane)][5] = rec.af[4];
  for (const auto& rec : own) row[rec.cell - c0] = rec.af;  // last: a record keeps its own values
}

// The dense arrays of the files, a byte of type and two of body id a cell, from the packed
// states a block at a time.
template <class T, class Field>
void put_unpacked(Sink& s, const CellStates& state, Field field) {
  constexpr std::size_t kBlock = 1 << 15;
  std::array<T, kBlock> block;
  for (std::size_t b = 0; b < state.size(); b += kBlock) {
    const std::size_t n = std::min(kBlock, state.size() - b);
    for (std::size_t i = 0; i < n; ++i) block[i] = T(field(b + i));
    s.bytes(block.data(), n * sizeof(T));
  }
}
void put_types(Sink& s, const CellStates& state) {
  put_unpacked<std::uint8_t>(s, state, [&](std::size_t c) { return state.type(c); });
}
void put_bodies(Sink& s, const CellStates& state) {
  put_unpacked<std::uint16_t>(s, state, [&](std::size_t c) { return state.body(c); });
}

void write_grid_vti(const MeshResult& r, const std::vector<CellFractions>& merged, std::ostream& o) {
  const Grid& g = r.grid;
  const std::uint64_t n = g.cell_count();
  std::vector<AppendedArray> arrays;
  arrays.push_back({"        <DataArray type=\"UInt8\" Name=\"type\" NumberOfComponents=\"1\"", n, [&](Sink& s) {
                      put_types(s, r.state);
                    }});
  arrays.push_back({"        <DataArray type=\"UInt16\" Name=\"body\" NumberOfComponents=\"1\"", 2 * n, [&](Sink& s) {
                      put_bodies(s, r.state);
                    }});
  arrays.push_back({"        <DataArray type=\"Float64\" Name=\"volume_fraction\" NumberOfComponents=\"1\"", 8 * n, [&](Sink& s) {
                      RowRecords records(merged);
                      std::vector<double> row(std::size_t(g.dims[0]));
                      for_each_row(g, [&](std::uint64_t c0, std::int64_t, std::int64_t) {
                        volume_fractions_of_row(r, records, c0, row);
                        s.bytes(row.data(), 8 * row.size());
                      });
                    }});
  arrays.push_back({"        <DataArray type=\"Float64\" Name=\"area_fraction\" NumberOfComponents=\"6\"", 48 * n, [&](Sink& s) {
                      NeighbourRows rows(merged);
                      std::vector<std::array<double, 6>> row(std::size_t(g.dims[0]));
                      for_each_row(g, [&](std::uint64_t c0, std::int64_t j, std::int64_t k) {
                        area_fractions_of_row(r, rows, c0, j, k, row);
                        s.bytes(row.data(), 48 * row.size());
                      });
                    }});
  std::vector<std::string> elements;
  offsets_into(arrays, elements);
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  const Vec3 origin = g.origin + r.frame;
  o << "  <ImageData WholeExtent=\"0 " << g.dims[0] << " 0 " << g.dims[1] << " 0 " << g.dims[2] << "\" Origin=\""
    << full(origin[0]) << " " << full(origin[1]) << " " << full(origin[2]) << "\" Spacing=\"" << full(g.spacing[0]) << " "
    << full(g.spacing[1]) << " " << full(g.spacing[2]) << "\">\n";
  o << "    <Piece Extent=\"0 " << g.dims[0] << " 0 " << g.dims[1] << " 0 " << g.dims[2] << "\">\n";
  o << "      <CellData Scalars=\"type\">\n";
  for (const auto& e : elements) o << e;
  o << "      </CellData>\n    </Piece>\n  </ImageData>\n";
  write_appended(o, arrays);
}

// The 1-based facet number in its file of a body face of r.cells[b] (meshed from r.bodies[b]).
std::uint32_t facet_of(const MeshResult& r, std::size_t b, const mesh::BodyFace& f) { return r.bodies[b].mesh.facet[f.triangle]; }

// Body faces worth drawing: the zero-area slivers that degenerate positions produce are left out.
bool drawable(const mesh::BodyFace& f) { return norm(f.vector_area) > 0; }

void write_surface_vtp(const MeshResult& r, std::ostream& o) {
  std::uint64_t polys = 0, points = 0;
  for (const auto& bc : r.cells)
    for (const auto& f : bc.faces)
      if (drawable(f)) ++polys, points += f.point_count;
  std::vector<AppendedArray> point_arrays, cell_arrays, poly_arrays;
  point_arrays.push_back({"        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"", 24 * points, [&](Sink& s) {
                            for (const auto& bc : r.cells)
                              for (const auto& f : bc.faces)
                                if (drawable(f))
                                  for (std::uint32_t k = 0; k < f.point_count; ++k) put(s, bc.points[f.first_point + k] + r.frame);
                          }});
  poly_arrays.push_back({"        <DataArray type=\"Int64\" Name=\"connectivity\"", 8 * points, [&](Sink& s) {
                           for (std::int64_t i = 0; i < std::int64_t(points); ++i) put(s, i);
                         }});
  poly_arrays.push_back({"        <DataArray type=\"Int64\" Name=\"offsets\"", 8 * polys, [&](Sink& s) {
                           std::int64_t off = 0;
                           for (const auto& bc : r.cells)
                             for (const auto& f : bc.faces)
                               if (drawable(f)) put(s, off += f.point_count);
                         }});
  cell_arrays.push_back({"        <DataArray type=\"Int64\" Name=\"cell\"", 8 * polys, [&](Sink& s) {
                           // A face's cell is the record whose range holds it (the faces are those ranges in order).
                           for (const auto& bc : r.cells)
                             for (const auto& c : bc.cells)
                               for (std::uint64_t k = c.first_face; k < c.first_face + c.face_count; ++k)
                                 if (drawable(bc.faces[k])) put(s, std::int64_t(c.cell));
                         }});
  cell_arrays.push_back({"        <DataArray type=\"Int32\" Name=\"body\"", 4 * polys, [&](Sink& s) {
                           for (const auto& bc : r.cells)
                             for (const auto& f : bc.faces)
                               if (drawable(f)) put(s, std::int32_t(bc.body));
                         }});
  cell_arrays.push_back({"        <DataArray type=\"Int32\" Name=\"facet\"", 4 * polys, [&](Sink& s) {
                           for (std::size_t b = 0; b < r.cells.size(); ++b)
                             for (const auto& f : r.cells[b].faces)
                               if (drawable(f)) put(s, std::int32_t(facet_of(r, b, f)));
                         }});
  std::vector<AppendedArray> all;
  for (auto* group : {&point_arrays, &cell_arrays, &poly_arrays})
    for (auto& a : *group) all.push_back(a);
  std::vector<std::string> el;
  offsets_into(all, el);
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  o << "  <PolyData>\n    <Piece NumberOfPoints=\"" << points << "\" NumberOfPolys=\"" << polys << "\">\n";
  o << "      <Points>\n" << el[0] << "      </Points>\n";
  o << "      <CellData Scalars=\"cell\">\n" << el[1] << el[2] << el[3] << "      </CellData>\n";
  o << "      <Polys>\n" << el[4] << el[5] << "      </Polys>\n";
  o << "    </Piece>\n  </PolyData>\n";
  write_appended(o, all);
}

void write_ccm(const MeshResult& r, const std::vector<RecordRef>& refs, std::ostream& out) {
  Sink o(out);
  const Grid& g = r.grid;
  // Points are written face by face (BodyCells::points has unused stretches between the clip
  // chunks' parts), so a face's first point in the file is the running count.
  std::vector<std::uint64_t> face_base(r.cells.size());
  std::uint64_t faces = 0, points = 0;
  for (std::size_t b = 0; b < r.cells.size(); ++b) {
    face_base[b] = faces;
    faces += r.cells[b].faces.size();
    for (const auto& f : r.cells[b].faces) points += f.point_count;
  }
  o.bytes("CUTCELL1", 8);
  put(o, std::uint32_t(1));
  put(o, std::uint32_t(r.bodies.size()));
  for (double v : g.origin + r.frame) put(o, v);
  for (double v : g.spacing) put(o, v);
  for (auto v : g.dims) put(o, std::int64_t(v));
  put(o, std::uint64_t(refs.size()));
  put(o, faces);
  put(o, points);
  put_types(o, r.state);
  put_bodies(o, r.state);
  for (const auto& ref : refs) {
    const auto& c = *ref.rec;
    put(o, std::int64_t(c.cell));
    put(o, std::uint32_t(r.cells[ref.body_index].body));
    put(o, std::uint32_t(c.cut ? 1 : 0));
    put(o, c.vf);
    for (double a : c.af) put(o, a);
    put(o, face_base[ref.body_index] + c.first_face);
    put(o, c.face_count);
    put(o, std::uint32_t(0));
  }
  std::uint64_t first_point = 0;
  for (std::size_t b = 0; b < r.cells.size(); ++b)
    for (const auto& f : r.cells[b].faces) {
      put(o, std::uint32_t(r.cells[b].body));
      put(o, facet_of(r, b, f));
      put(o, first_point);
      first_point += f.point_count;
      put(o, f.point_count);
      put(o, std::uint32_t(0));
      for (double v : f.vector_area) put(o, v);
    }
  for (const auto& bc : r.cells)
    for (const auto& f : bc.faces)
      for (std::uint32_t k = 0; k < f.point_count; ++k) put(o, bc.points[f.first_point + k] + r.frame);
  o.flush();
}

// File and solid names come from the user's files: quotes, backslashes, tabs and other control
// characters must not break the JSON.
std::string json_escape(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') out += '\\', out += char(c);
    else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else out += char(c);
  }
  return out;
}

void write_summary_json(const MeshResult& r, double total_seconds, const std::vector<std::string>& files, std::ostream& o) {
  const Grid& g = r.grid;
  auto vec = [](const auto& v) { return "[" + full(double(v[0])) + ", " + full(double(v[1])) + ", " + full(double(v[2])) + "]"; };
  o << "{\n  \"grid\": {\"origin\": " << vec(g.origin + r.frame) << ", \"spacing\": " << vec(g.spacing) << ", \"dims\": ["
    << g.dims[0] << ", " << g.dims[1] << ", " << g.dims[2] << "], \"cells\": " << g.cell_count() << "},\n";
  o << "  \"bodies\": [";
  for (std::size_t b = 0; b < r.bodies.size(); ++b) {
    const std::string src = json_escape(r.bodies[b].source);
    o << (b ? ", " : "") << "{\"id\": " << r.bodies[b].id << ", \"source\": \"" << src << "\", \"triangles\": "
      << r.bodies[b].mesh.triangles.size() << ", \"volume\": " << full(r.checks[b].volume) << ", \"area\": " << full(r.checks[b].area)
      << ", \"shells\": " << r.checks[b].shells << ", \"flipped\": " << (r.checks[b].flipped ? "true" : "false") << "}";
  }
  o << "],\n";
  o << "  \"union\": [";
  for (std::size_t i = 0; i < r.unions.groups.size(); ++i) {
    const auto& g = r.unions.groups[i];
    o << (i ? ", " : "") << "{\"bodies\": \"" << g.bodies << "\", \"method\": \"" << g.method << "\", \"triangles\": " << g.triangles
      << ", \"exact_volume\": " << full(g.exact_volume) << "}";
  }
  o << "],\n";
  o << "  \"counts\": {\"cut\": " << r.cut << ", \"inner\": " << r.inner << ", \"outer\": " << r.outer
    << ", \"candidates\": " << r.candidates << ", \"body_faces\": " << r.body_faces << "},\n";
  const double rel = r.mesh_volume != 0 ? (r.fraction_volume - r.mesh_volume) / r.mesh_volume : 0;
  o << "  \"volumes\": {\"mesh\": " << full(r.mesh_volume) << ", \"sum_of_fractions\": " << full(r.fraction_volume)
    << ", \"relative_difference\": " << full(rel) << "},\n";
  o << "  \"max_closure\": " << full(r.max_closure) << ",\n";
  o << "  \"predicates\": {\"filtered\": " << r.filtered_predicates << ", \"exact\": " << r.exact_predicates << "},\n";
  o << "  \"exact_path\": {\"flagged_cells\": " << r.flagged << ", \"recomputed_cells\": " << r.recomputed
    << ", \"cells_with_exact_decisions\": " << r.exact_decision_cells << "},\n";
  if (r.verify) {
    const auto& v = *r.verify;
    o << "  \"verify\": {\"method\": \"" << v.method << "\", \"cells\": " << v.cells << ", \"max_vf_deviation\": " << full(v.max_vf)
      << ", \"max_af_deviation\": " << full(v.max_af) << ", \"over_tolerance\": " << v.over_tolerance.size()
      << ", \"seconds\": " << full(v.seconds) << "},\n";
  }
  o << "  \"timings\": {";
  for (std::size_t i = 0; i < r.timings.size(); ++i) o << (i ? ", " : "") << "\"" << r.timings[i].stage << "\": " << full(r.timings[i].seconds);
  o << ", \"total\": " << full(total_seconds) << "},\n";
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  o << "  \"files\": [";
  for (std::size_t i = 0; i < files.size(); ++i) o << (i ? ", " : "") << "\"" << files[i] << "\"";
  o << "],\n";
  o << "  \"threads\": " << r.threads << ",\n  \"peak_memory_mib\": " << full(double(usage.ru_maxrss) / 1024.0) << "\n}\n";
}

}  // namespace

std::vector<CellFractions> merged_fractions(const MeshResult& r) {
  std::vector<CellFractions> merged;
  for (const auto& ref : records_in_cell_order(r)) {
    if (merged.empty() || merged.back().cell != ref.cell) merged.push_back({ref.cell, 0, {}});
    merged.back().vf += ref.rec->vf;
    for (int d = 0; d < 6; ++d) merged.back().af[d] += ref.rec->af[d];
  }
  return merged;
}

void write_outputs(const MeshResult& r, const OutputOptions& options) {
  const fs::path dir(options.dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) fail(ErrorKind::BadInput, options.dir + ": cannot create output folder");
  const auto refs = records_in_cell_order(r);
  const auto merged = merged_fractions(r);
  // The files are written side by side (largest first), each to its own temporary file.
  std::vector<std::pair<const char*, std::function<void(std::ostream&)>>> writers;
  if (options.grid_vti) writers.push_back({"grid.vti", [&](std::ostream& o) { write_grid_vti(r, merged, o); }});
  if (options.mesh_ccm) writers.push_back({"mesh.ccm", [&](std::ostream& o) { write_ccm(r, refs, o); }});
  if (options.surface_vtp) writers.push_back({"surface.vtp", [&](std::ostream& o) { write_surface_vtp(r, o); }});
  if (options.cells_txt) writers.push_back({"cells.txt", [&](std::ostream& o) { write_cells_txt(r, refs, options.precision, o); }});
  std::vector<std::string> names;
  for (const auto& w : writers) names.push_back(w.first);
  names.push_back("summary.json");
  writers.push_back({"summary.json", [&](std::ostream& o) { write_summary_json(r, options.total_seconds, names, o); }});
  std::vector<std::unique_ptr<AtomicFile>> files;
  for (const auto& [name, writer] : writers) files.push_back(std::make_unique<AtomicFile>(dir / name));
  parallel_for(writers.size(), threads_from(options.threads, options.pool), [&](std::size_t k) {
    files[k]->write(writers[k].second);
  });
  for (auto& f : files) f->commit();  // all complete: now replace the old files
}

}  // namespace cutcell::io
