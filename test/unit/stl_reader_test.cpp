#include <cutcell/error.hpp>
#include <cutcell/io.hpp>
#include <cutcell/mesher.hpp>

#include "checks.hpp"
#include "shapes.hpp"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include <sys/stat.h>
#include <unistd.h>
#include <iomanip>
#include <limits>

namespace cutcell::test {
namespace {

std::string ascii_stl(const TriangleMesh& m, const std::string& name = "part") {
  std::string s = "solid " + name + "\n";
  char buf[256];
  for (const auto& t : m.triangles) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (auto v : t) {
      std::snprintf(buf, sizeof buf, "      vertex %.17g %.17g %.17g\n", m.vertices[v][0], m.vertices[v][1], m.vertices[v][2]);
      s += buf;
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid " + name + "\n";
}

std::string binary_stl(const TriangleMesh& m, const std::string& header = "solid binary file") {
  std::string s(80, ' ');
  std::memcpy(s.data(), header.data(), std::min<std::size_t>(80, header.size()));
  const auto n = std::uint32_t(m.triangles.size());
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : m.triangles) {
    float f[12] = {};
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a) f[3 + 3 * c + a] = float(m.vertices[t[c]][a]);
    s.append(reinterpret_cast<const char*>(f), 48);
    s.append(2, '\0');
  }
  return s;
}

std::string error_of(const std::string& bytes) {
  return error_message([&] { io::parse_stl(bytes, "bad.stl", nullptr); });
}

// Files are read side by side, the largest first, but bodies, warnings and the error come in the
// order of the files: the first file's warning, then the second's error (not the third's warning,
// though the third, the largest, is read first).
TEST(ReadBodies, FilesInTheirOrderForAnyThreads) {
  const auto dir = std::filesystem::temp_directory_path() / ("cutcell_read_bodies_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto no_end = [](const std::string& stl) { return stl.substr(0, stl.rfind("endsolid")); };
  const std::string a = (dir / "a.stl").string(), b = (dir / "b.stl").string(), c = (dir / "c.stl").string();
  std::ofstream(a) << no_end(ascii_stl(box({0, 0, 0}, {1, 1, 1})));
  std::ofstream(b) << "";
  std::ofstream(c) << no_end(ascii_stl(merged(box({2, 0, 0}, {3, 1, 1}), box({4, 0, 0}, {5, 1, 1}))));
  for (int threads : {1, 2, 3}) {
    std::vector<std::string> warnings;
    Reporter rep{[&](const std::string& w) { warnings.push_back(w); }, nullptr};
    const auto bodies = read_bodies({a, c}, rep, threads);
    ASSERT_EQ(bodies.size(), 2u);
    EXPECT_EQ(bodies[0].source, a + " (solid 'part')");
    EXPECT_EQ(bodies[0].id, 1);
    EXPECT_EQ(bodies[1].source, c + " (solid 'part')");
    EXPECT_EQ(bodies[1].id, 2);
    EXPECT_EQ(warnings, (std::vector<std::string>{a + ": missing 'endsolid' at end of file", c + ": missing 'endsolid' at end of file"}));
    warnings.clear();
    try {
      read_bodies({a, b, c}, rep, threads);
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), b + ": empty file");
    }
    EXPECT_EQ(warnings, (std::vector<std::string>{a + ": missing 'endsolid' at end of file"})) << threads << " threads";
  }
  std::filesystem::remove_all(dir);
}

// One body a solid block: the first body past the largest id is named, with its file.
TEST(ReadBodies, TooManyBodiesNameTheFirstOnePastTheLimit) {
  const auto dir = std::filesystem::temp_directory_path() / ("cutcell_many_bodies_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "many.stl").string();
  for (const std::uint32_t solids : {std::uint32_t(CellStates::kMaxBody), std::uint32_t(CellStates::kMaxBody) + 2}) {
    {
      std::ofstream out(path);
      for (std::uint32_t k = 1; k <= solids; ++k)
        out << "solid s" << k << "\nfacet normal 0 0 1\nouter loop\nvertex " << k << " 0 0\nvertex " << k + 1 << " 0 0\nvertex " << k
            << " 1 0\nendloop\nendfacet\nendsolid s" << k << "\n";
    }
    const std::string message = error_message([&] {
      const auto bodies = read_bodies({path}, silent(), 1);
      EXPECT_EQ(bodies.size(), solids);
      EXPECT_EQ(bodies.back().id, int(solids));
    });
    if (solids == CellStates::kMaxBody)
      EXPECT_EQ(message, "no error");
    else
      EXPECT_EQ(message, path + " (solid 's16384'): body 16384 of 16385: at most 16383 bodies (a cell's body id has 14 bits); merge solids or files");
  }
  std::filesystem::remove_all(dir);
}

// read_file takes the file's size as a hint only: a pipe (size 0) longer than its first buffer is
// read to its end, byte for byte, and so is a regular file.
TEST(ReadFile, PipesAndFilesAreReadWhole) {
  const auto dir = std::filesystem::temp_directory_path() / ("cutcell_read_file_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::string want(3 << 20, '\0');
  for (std::size_t i = 0; i < want.size(); ++i) want[i] = char((i * 2654435761u) >> 13);
  const std::string fifo = (dir / "model.stl").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] { std::ofstream(fifo, std::ios::binary).write(want.data(), std::streamsize(want.size())); });
  const std::string got = io::read_file(fifo);
  writer.join();
  EXPECT_EQ(got.size(), want.size());
  EXPECT_TRUE(got == want);
  const std::string file = (dir / "plain.stl").string();
  std::ofstream(file, std::ios::binary).write(want.data(), std::streamsize(want.size()));
  EXPECT_TRUE(io::read_file(file) == want);
  std::filesystem::remove_all(dir);
}

TEST(StlReader, AsciiAndBinaryOfTheSameModelGiveIdenticalResults) {
  // float-representable coordinates, so both encodings hold the same numbers
  const auto m = transformed(uv_sphere({0.25, 0.5, 0.125}, 1.0, 10, 20), rotation({1, 1, 0}, 0.5), {0, 0, 0});
  TriangleMesh mf = m;
  for (auto& v : mf.vertices)
    for (double& x : v) x = double(float(x));
  const auto a = io::parse_stl(ascii_stl(mf), "a.stl", nullptr);
  const auto b = io::parse_stl(binary_stl(mf), "b.stl", nullptr);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  for (std::size_t i = 0; i < a[0].corners.size(); ++i)
    ASSERT_EQ(a[0].corners[i], b[0].corners[i]) << "corner " << i << " " << std::setprecision(17) << a[0].corners[i][0] << " " << b[0].corners[i][0];
  Body ba{1, "a", io::weld(a[0], nullptr)}, bb{1, "b", io::weld(b[0], nullptr)};
  const auto ra = mesh_one(ba, cells_grid(3000)), rb = mesh_one(bb, cells_grid(3000));
  const auto fa = io::merged_fractions(ra), fb = io::merged_fractions(rb);
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fa[i].cell, fb[i].cell);
    EXPECT_EQ(fa[i].vf, fb[i].vf);
    EXPECT_EQ(fa[i].af, fb[i].af);
  }
}

TEST(StlReader, BinaryStartingWithSolidIsReadAsBinary) {
  const auto m = box({0, 0, 0}, {1, 1, 1});
  const auto s = io::parse_stl(binary_stl(m, "solid looks like ascii"), "b.stl", nullptr);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].corners.size(), 36u);
}

TEST(StlReader, WeldsByExactCoordinatesAndMinusZero) {
  TriangleSoup soup;
  soup.source = "w";
  soup.corners = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-0.0, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const auto m = io::weld(soup, nullptr);
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 2u);
}

TEST(StlReader, AsciiDetailsAreAccepted) {
  const std::string text =
      "\xEF\xBB\xBFSOLID my part name\r\n facet NORMAL 0 0 1\r\n\touter loop\r\n vertex 0 0 0\r\n vertex 1 0 0\r\n"
      " vertex 0 1 0\r\n endloop\r\n endfacet\r\nendsolid\r\nsolid second\nfacet normal 0 0 0 outer loop vertex 0 0 1e0 vertex 1 0 1 "
      "vertex 0 1 1 endloop endfacet endsolid second\n";
  const auto s = io::parse_stl(text, "a.stl", nullptr);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].name, "my part name");
  EXPECT_EQ(s[1].corners[0][2], 1.0);
}

TEST(StlReader, BadFilesGiveClearErrors) {
  const auto m = box({0, 0, 0}, {1, 1, 1});
  const auto bin = binary_stl(m, "header");
  EXPECT_NE(error_of(bin.substr(0, bin.size() - 10)).find("does not match"), std::string::npos);
  EXPECT_NE(error_of("").find("empty"), std::string::npos);
  EXPECT_NE(error_of("hello").find("not an STL"), std::string::npos);
  EXPECT_NE(error_of("solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 nan\n").find(":4:"), std::string::npos);
  EXPECT_NE(error_of("solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 1,5 vertex").find("number"), std::string::npos);
  EXPECT_NE(error_of("solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\nendloop\n")
                .find("more than three"),
            std::string::npos);
  EXPECT_NE(error_of("solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0").find("end of file"), std::string::npos);
  std::string nan_bin = bin;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan_bin.data() + 84 + 50 * 3 + 12, &nan, 4);
  EXPECT_NE(error_of(nan_bin).find("facet 4"), std::string::npos);
  std::string zero = bin.substr(0, 84);
  std::memset(zero.data() + 80, 0, 4);
  EXPECT_NE(error_of(zero).find("zero facets"), std::string::npos);
}

// A binary STL welded as it is read is the mesh weld() makes of the whole file, warnings and
// errors included: across several blocks (6,400 facets), with -0.0 corners and a facet that
// collapses (dropped, numbered as in the file), a non-finite corner past the first block, and
// files it leaves to the whole-file path (a truncated binary, an ASCII file) with the same answer.
TEST(StlReader, BinaryWeldedAsReadIsTheWholeFileWelded) {
  const auto dir = std::filesystem::temp_directory_path() / ("cutcell_weld_binary_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& bytes) {
    const std::string path = (dir / name).string();
    std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    return path;
  };
  TriangleMesh m = uv_sphere({0.25, -0.5, 0.125}, 1.0, 40, 80);
  m.vertices.push_back({-0.0, 0.5, 0.0});
  m.vertices.push_back({0.0, 0.5, -0.0});
  m.vertices.push_back({1.0, 2.0, 3.0});
  const auto last = std::uint32_t(m.vertices.size() - 1);
  m.triangles.push_back({last - 2, last - 1, last});  // corners 0 and 1 weld: dropped
  m.triangles.push_back({last - 1, last, 0});
  const auto whole = [](const std::string& path, std::vector<std::string>& warnings) {
    return io::weld(io::read_stl(path, nullptr).at(0), [&](const std::string& w) { warnings.push_back(w); });
  };
  const std::string good = write("good.stl", binary_stl(m));
  std::vector<std::string> warned_whole, warned_read;
  const TriangleMesh want = whole(good, warned_whole);
  const auto got = io::weld_binary_stl(good, [&](const std::string& w) { warned_read.push_back(w); });
  ASSERT_TRUE(got);
  EXPECT_GT(want.triangles.size(), 6000u);
  EXPECT_EQ(got->vertices, want.vertices);
  EXPECT_EQ(got->triangles, want.triangles);
  EXPECT_EQ(got->facet, want.facet);
  EXPECT_EQ(warned_read, warned_whole);
  ASSERT_EQ(warned_read.size(), 1u);
  EXPECT_NE(warned_read[0].find("first: facet " + std::to_string(m.triangles.size() - 1)), std::string::npos);
  const auto solids = io::read_welded_model(good, nullptr);
  ASSERT_EQ(solids.size(), 1u);
  EXPECT_EQ(solids[0].mesh.triangles, want.triangles);

  std::string nan_bytes = binary_stl(m);
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(nan_bytes.data() + 84 + 50 * 2000 + 12 + 12 * 2 + 4, &inf, 4);
  const std::string nan_file = write("inf.stl", nan_bytes);
  const std::string nan_whole = error_message([&] { io::read_stl(nan_file, nullptr); });
  EXPECT_NE(nan_whole.find("facet 2001 has a non-finite"), std::string::npos);
  EXPECT_EQ(error_message([&] { io::weld_binary_stl(nan_file, nullptr); }), nan_whole);

  const std::string truncated = write("short.stl", binary_stl(m, "header").substr(0, 84 + 50 * 100));
  EXPECT_FALSE(io::weld_binary_stl(truncated, nullptr));
  EXPECT_NE(error_message([&] { io::read_welded_model(truncated, nullptr); }).find("does not match the binary facet count"), std::string::npos);
  const std::string text = write("text.stl", ascii_stl(box({0, 0, 0}, {1, 1, 1}), "cube"));
  EXPECT_FALSE(io::weld_binary_stl(text, nullptr));
  const auto cube = io::read_welded_model(text, nullptr);
  ASSERT_EQ(cube.size(), 1u);
  EXPECT_EQ(cube[0].name, "cube");
  EXPECT_EQ(cube[0].mesh.triangles.size(), 12u);
  std::filesystem::remove_all(dir);
}

// Every model file of the test catalogue (good and bad, all four formats) and the reference
// models: read_welded_model() gives what weld() makes of read_model()'s soups, or the same
// error, with the same warnings in the same order.
TEST(Readers, WeldedAsReadIsTheSoupWelded) {
  std::vector<std::string> files;
  for (const char* dir : {"/test/data/good", "/test/data/bad", "/reference_models"})
    for (const auto& e : std::filesystem::directory_iterator(std::string(CUTCELL_SOURCE_DIR) + dir))
      if (e.path().extension() != ".txt" && e.path().extension() != ".json" && e.is_regular_file()) files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  std::size_t read = 0, refused = 0;
  for (const auto& f : files) {
    std::vector<std::string> warned_soup, warned_read;
    std::vector<io::WeldedSolid> want, got;
    const std::string soup_error = error_message([&] {
      const WarningSink warn = [&](const std::string& w) { warned_soup.push_back(w); };
      for (const auto& soup : io::read_model(f, warn)) want.push_back({soup.name, io::weld(soup, warn)});
    });
    const std::string read_error = error_message([&] { got = io::read_welded_model(f, [&](const std::string& w) { warned_read.push_back(w); }); });
    EXPECT_EQ(read_error, soup_error) << f;
    EXPECT_EQ(warned_read, warned_soup) << f;
    ASSERT_EQ(got.size(), want.size()) << f;
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].name, want[i].name) << f;
      EXPECT_EQ(got[i].mesh.vertices, want[i].mesh.vertices) << f;
      EXPECT_EQ(got[i].mesh.triangles, want[i].mesh.triangles) << f;
      EXPECT_EQ(got[i].mesh.facet, want[i].mesh.facet) << f;
    }
    (soup_error == "no error" ? read : refused) += 1;
  }
  EXPECT_GT(read, 20u);
  EXPECT_GT(refused, 30u);
}

// The welder's two ways of adding facets do not mix, and listed points are indexed within the list:
// a reader's bug is an exception, not facets naming the wrong vertices.
TEST(Welder, TheTwoWaysDoNotMix) {
  const std::vector<Vec3> points{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  {
    io::Welder w("listed", 4);
    w.list_points(points);
    w.add_facet_of(0, 2, 1);
    EXPECT_THROW(w.add_facet({0, 0, 0}, {1, 0, 0}, {0, 0, 1}), std::logic_error);
    EXPECT_THROW(w.add_facet_of(0, 1, 4), std::logic_error);
    EXPECT_THROW(w.list_points(points), std::logic_error);
    w.add_facet_of(0, 1, 3);
    const TriangleMesh m = std::move(w).finish({});
    EXPECT_EQ(m.triangles.size(), 2u);
    EXPECT_EQ(m.vertices.size(), 4u);
  }
  {
    io::Welder w("by position", 4);
    w.add_facet({0, 0, 0}, {0, 1, 0}, {1, 0, 0});
    EXPECT_THROW(w.list_points(points), std::logic_error);
    EXPECT_THROW(w.add_facet_of(0, 1, 2), std::logic_error);
  }
}

}  // namespace
}  // namespace cutcell::test
