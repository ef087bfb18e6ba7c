// Our OFF/PLY readers against CGAL's on every mesh of Debian's libcgal-demo data: the same
// triangles with the same coordinates, in the same order (CGAL is the independent reading here;
// the tool does not use it because it is unsafe on malformed files).
#include "oracle/cgal_reader.hpp"

#include <cutcell/error.hpp>
#include <cutcell/io.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace cutcell::test {
namespace {

struct Tally {
  int compared = 0, both_refused = 0;
};

void compare_readings(const std::string& path, Tally& tally) {
  SCOPED_TRACE(path);
    std::optional<TriangleSoup> theirs, ours;
    try {
      theirs = oracle::read_with_cgal(path);
    } catch (const Error&) {
    }
    try {
      ours = io::read_model(path, nullptr).front();
    } catch (const Error& e) {
      // Files CGAL reads but we refuse must be refused for a reason a user can act on.
    EXPECT_FALSE(theirs) << "ours refused what CGAL read: " << e.what();
    std::cout << "refused by both: " << e.what() << "\n";
    ++tally.both_refused;
    return;
  }
  ASSERT_TRUE(theirs) << "ours read what CGAL refused";
  ASSERT_EQ(ours->corners.size(), theirs->corners.size());
  for (std::size_t c = 0; c < ours->corners.size(); ++c) ASSERT_EQ(ours->corners[c], theirs->corners[c]) << "corner " << c;
  ++tally.compared;
}

bool is_polygon_file(const std::filesystem::path& p) {
  const auto ext = p.extension().string();
  return ext == ".off" || ext == ".ply" || ext == ".obj";
}

TEST(ReadersVsCgal, EveryLibCgalDemoMeshReadsTheSame) {
  const std::filesystem::path dir = CUTCELL_CGAL_DATA;
  ASSERT_TRUE(std::filesystem::exists(dir)) << dir << " missing: install libcgal-demo (scripts/setup does)";
  Tally tally;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (is_polygon_file(entry.path())) compare_readings(entry.path().string(), tally);
  EXPECT_GT(tally.compared, 100);
  std::cout << tally.compared << " meshes read the same, " << tally.both_refused << " refused by both\n";
}

// The fuzzer's seeds cover what the demo data lacks: OBJ with slashes, binary PLY, quads. Their
// first byte picks the format for the fuzzer and is not part of the file.
TEST(ReadersVsCgal, FuzzSeedsReadTheSame) {
  const std::filesystem::path seeds = std::filesystem::path(CUTCELL_SOURCE_DIR) / "test/fuzz/seeds_polygon";
  const auto tmp = std::filesystem::temp_directory_path() / ("cutcell-readers-" + std::to_string(::getpid()));
  std::filesystem::create_directories(tmp);
  Tally tally;
  for (const auto& entry : std::filesystem::directory_iterator(seeds)) {
    if (!is_polygon_file(entry.path())) continue;
    const std::string bytes = io::read_file(entry.path().string());
    const auto copy = tmp / entry.path().filename();
    std::ofstream(copy, std::ios::binary) << bytes.substr(1);
    compare_readings(copy.string(), tally);
  }
  std::filesystem::remove_all(tmp);
  EXPECT_EQ(tally.compared, 6);
}

}  // namespace
}  // namespace cutcell::test
