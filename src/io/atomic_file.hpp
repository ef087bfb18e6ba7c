#pragma once
// A file written under a temporary name in its target folder; commit() renames it into place,
// and an uncommitted file is removed, so readers only ever see complete files.
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <ostream>
#include <streambuf>
#include <string>
#include <thread>

namespace cutcell::io {

// A file's stream buffer that can hand each full buffer to a helper thread to write, so that
// computing the next bytes overlaps the kernel's copy into the page cache (at 16 million cells
// grid.vti is 950 MB, and that copy took as long as computing it).
class FileBuf : public std::streambuf {
 public:
  FileBuf(const std::filesystem::path& path, bool background);
  FileBuf(const FileBuf&) = delete;
  FileBuf& operator=(const FileBuf&) = delete;
  ~FileBuf() override;
  bool is_open() const { return fd_ >= 0; }
  // Writes what is left, waits for the helper and closes the file: false if any write failed.
  bool close();

 protected:
  int_type overflow(int_type c) override;
  int sync() override;

 private:
  bool hand_over();  // the filled buffer to the helper (or written here); false after a failure
  bool write_all(const char* p, std::size_t n);
  void helper_loop(std::stop_token stop);

  int fd_ = -1;
  std::unique_ptr<char[]> fill_, spare_;
  std::size_t spare_size_ = 0;  // bytes of spare_ waiting for the helper
  bool failed_ = false;
  std::mutex mutex_;
  std::condition_variable_any ready_;
  std::jthread helper_;  // last: stopped and joined before the buffers go
};

class AtomicFile {
 public:
  // `background`: writes from a helper thread (for runs allowed more than one thread).
  explicit AtomicFile(std::filesystem::path target, bool background = false);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();
  std::ostream& stream() { return out_; }
  // Flushes and closes the temporary file; throws if anything failed to be written.
  void finish();
  // Renames the finished temporary file over the target.
  void commit();

 private:
  std::filesystem::path target_, temp_;
  FileBuf buf_;
  std::ostream out_;
  bool finished_ = false, committed_ = false;
};

}  // namespace cutcell::io
