#pragma once
// A file written under a temporary name in its target folder; commit() renames it into place,
// and an uncommitted file is removed, so readers only ever see complete files.
#include <filesystem>
#include <fstream>
#include <string>

namespace cutcell::io {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();
  std::ofstream& stream() { return out_; }
  // Flushes and closes the temporary file; throws if anything failed to be written.
  void finish();
  // Renames the finished temporary file over the target.
  void commit();

 private:
  std::filesystem::path target_, temp_;
  std::ofstream out_;
  bool finished_ = false, committed_ = false;
};

}  // namespace cutcell::io
