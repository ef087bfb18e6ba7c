#include "io/atomic_file.hpp"

#include <cutcell/error.hpp>

#include <cerrno>

#include <fcntl.h>
#include <unistd.h>

namespace cutcell::io {
namespace {
constexpr std::size_t kBuffer = std::size_t(4) << 20;

std::filesystem::path temp_name(const std::filesystem::path& target) {
  return target.parent_path() / ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()));
}
}  // namespace

FileBuf::FileBuf(const std::filesystem::path& path, bool background)
    : fd_(::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644)), fill_(std::make_unique_for_overwrite<char[]>(kBuffer)) {
  setp(fill_.get(), fill_.get() + kBuffer);
  if (fd_ >= 0 && background) {
    spare_ = std::make_unique_for_overwrite<char[]>(kBuffer);
    helper_ = std::jthread([this](std::stop_token stop) { helper_loop(stop); });
  }
}

FileBuf::~FileBuf() {
  if (helper_.joinable()) helper_.request_stop(), helper_.join();
  if (fd_ >= 0) ::close(fd_);
}

bool FileBuf::write_all(const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w, n -= std::size_t(w);
  }
  return true;
}

void FileBuf::helper_loop(std::stop_token stop) {
  std::unique_lock lock(mutex_);
  while (ready_.wait(lock, stop, [&] { return spare_size_ > 0; })) {
    const std::size_t n = spare_size_;
    lock.unlock();
    const bool ok = write_all(spare_.get(), n);
    lock.lock();
    failed_ = failed_ || !ok;
    spare_size_ = 0;
    ready_.notify_all();
  }
}

bool FileBuf::hand_over() {
  const auto n = std::size_t(pptr() - pbase());
  bool ok;
  if (!helper_.joinable()) {
    failed_ = failed_ || (n > 0 && !write_all(pbase(), n));
    ok = !failed_;
  } else {
    std::unique_lock lock(mutex_);
    ready_.wait(lock, [&] { return spare_size_ == 0; });
    ok = !failed_;
    if (ok && n > 0) {
      std::swap(fill_, spare_);
      spare_size_ = n;
      ready_.notify_all();
    }
  }
  setp(fill_.get(), fill_.get() + kBuffer);
  return ok;
}

FileBuf::int_type FileBuf::overflow(int_type c) {
  if (!hand_over()) return traits_type::eof();
  if (!traits_type::eq_int_type(c, traits_type::eof())) {
    *pptr() = traits_type::to_char_type(c);
    pbump(1);
  }
  return traits_type::not_eof(c);
}

int FileBuf::sync() {
  bool ok = hand_over();
  if (helper_.joinable()) {
    std::unique_lock lock(mutex_);
    ready_.wait(lock, [&] { return spare_size_ == 0; });
    ok = !failed_;
  }
  return ok ? 0 : -1;
}

bool FileBuf::close() {
  if (fd_ < 0) return false;
  bool ok = sync() == 0;
  if (helper_.joinable()) helper_.request_stop(), helper_.join();
  ok = ::close(fd_) == 0 && ok;
  fd_ = -1;
  return ok;
}

AtomicFile::AtomicFile(std::filesystem::path target, bool background)
    : target_(std::move(target)), temp_(temp_name(target_)), buf_(temp_, background), out_(&buf_) {
  if (!buf_.is_open()) fail(ErrorKind::BadInput, temp_.string() + ": cannot create file");
  out_.exceptions(std::ios::badbit);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

void AtomicFile::finish() {
  bool ok = true;
  try {
    out_.flush();
  } catch (const std::ios_base::failure&) {
    ok = false;
  }
  ok = buf_.close() && ok;
  if (!ok) fail(ErrorKind::BadInput, target_.string() + ": write failed (disk full?)");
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
