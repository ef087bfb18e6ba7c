#include <cutcell/error.hpp>

#include "io/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace cutcell::io {
namespace {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("cutcell_atomic_" + name + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Several MiB of bytes that differ from their neighbours, so a lost or repeated piece shows.
std::string pattern(std::size_t n) {
  std::string s(n, '\0');
  for (std::size_t i = 0; i < n; ++i) s[i] = char((i * 2654435761u) >> 13);
  return s;
}

TEST(AtomicFile, WritesEveryByteInOrder) {
  const auto dir = fresh_dir("order");
  const std::string data = pattern((std::size_t(9) << 20) + 12345);
  {
    AtomicFile f(dir / "out.bin");
    f.write([&](std::ostream& o) {
      for (std::size_t at = 0; at < data.size();) {
        const std::size_t n = std::min<std::size_t>(data.size() - at, 1 + at % 700001);
        o.write(data.data() + at, std::streamsize(n));
        at += n;
      }
      o << 'x';
    });
    f.commit();
  }
  EXPECT_EQ(slurp(dir / "out.bin"), data + 'x');
  fs::remove_all(dir);
}

TEST(AtomicFile, AFailedRunLeavesTheEarlierFile) {
  const auto dir = fresh_dir("failed");
  std::ofstream(dir / "out.txt") << "earlier good file";
  {
    AtomicFile f(dir / "out.txt");
    f.write([&](std::ostream& o) { o << pattern(5 << 20); });
    // destroyed without commit: as when a later writer fails
  }
  EXPECT_EQ(slurp(dir / "out.txt"), "earlier good file");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1) << "temporary file removed";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cutcell::io
