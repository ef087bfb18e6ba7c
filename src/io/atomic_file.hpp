#pragma once
// A file written (write()) under a temporary name in its target folder; commit() renames it into
// place, and an uncommitted file is removed, so readers only ever see complete files.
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
  // write(stream), then finish(): a stream failure on the way (disk full, quota, file size limit)
  // becomes one clear error naming the file.
  template <class Writer>
  void write(Writer&& writer) {
    try {
      writer(out_);
    } catch (const std::ios_base::failure&) {
      fail_write();
    }
    finish();
  }
  // Renames the finished temporary file over the target.
  void commit();

 private:
  // Flushes and closes the temporary file; throws if anything failed to be written.
  void finish();
  [[noreturn]] void fail_write() const;
  std::filesystem::path target_, temp_;
  std::ofstream out_;
  bool finished_ = false, committed_ = false;
};

}  // namespace cutcell::io
