#include "io/atomic_file.hpp"

#include <cutcell/error.hpp>

#include <unistd.h>

namespace cutcell::io {

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  temp_ = target_.parent_path() / ("." + target_.filename().string() + ".tmp" + std::to_string(::getpid()));
  out_.open(temp_, std::ios::binary | std::ios::trunc);
  if (!out_) fail(ErrorKind::BadInput, temp_.string() + ": cannot create file");
  out_.exceptions(std::ios::badbit);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    out_.exceptions(std::ios::goodbit);  // a failed stream's close would throw: not from a destructor
    out_.close();
    std::filesystem::remove(temp_, ec);
  }
}

void AtomicFile::fail_write() const {
  fail(ErrorKind::BadInput, target_.string() + ": write failed (disk full?); earlier outputs are left as they were");
}

void AtomicFile::finish() {
  try {
    out_.flush();
    out_.close();
  } catch (const std::ios_base::failure&) {
    fail_write();
  }
  if (out_.fail()) fail_write();
  finished_ = true;
}

void AtomicFile::commit() {
  if (!finished_) finish();
  std::error_code ec;
  std::filesystem::rename(temp_, target_, ec);
  if (ec) fail(ErrorKind::BadInput, target_.string() + ": cannot rename into place: " + ec.message());
  committed_ = true;
}

}  // namespace cutcell::io
