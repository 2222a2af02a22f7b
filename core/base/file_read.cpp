#include "core/base/file_read.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace qs {
namespace {

std::string Prefix(const std::string& what, const std::string& path) {
  return (what.empty() ? std::string() : what + " ") + path + ": ";
}

std::string KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a pipe";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// Owns a descriptor opened for reading and checked to be a regular file of at most max_bytes.
class CheckedFd {
 public:
  CheckedFd(const std::string& path, std::size_t max_bytes, const std::string& what) {
    if (path.empty()) throw InputError(what + ": expected a file name, got an empty one");
    // O_NONBLOCK: opening a FIFO with no writer must not block; cleared again for a regular file.
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
    if (fd_ < 0) {
      const int e = errno;
      if (e == ENOENT) throw InputError(Prefix(what, path) + "no such file");
      if (e == EACCES) throw InputError(Prefix(what, path) + "permission denied");
      throw InputError(Prefix(what, path) + "cannot open (" + std::strerror(e) + ")");
    }
    struct stat st {};
    if (::fstat(fd_, &st) != 0) {
      const int e = errno;
      Close();
      throw InputError(Prefix(what, path) + "cannot stat (" + std::strerror(e) + ")");
    }
    if (!S_ISREG(st.st_mode)) {
      Close();
      throw InputError(Prefix(what, path) + "expected a regular file, got " + KindOf(st.st_mode));
    }
    if (static_cast<unsigned long long>(st.st_size) > max_bytes) {
      Close();
      throw InputError(Prefix(what, path) + "expected at most " + std::to_string(max_bytes) + " bytes, got " +
                       std::to_string(static_cast<unsigned long long>(st.st_size)));
    }
    const int flags = ::fcntl(fd_, F_GETFL);
    if (flags >= 0) ::fcntl(fd_, F_SETFL, flags & ~O_NONBLOCK);
    size_ = static_cast<std::size_t>(st.st_size);
  }
  ~CheckedFd() { Close(); }
  CheckedFd(const CheckedFd&) = delete;
  CheckedFd& operator=(const CheckedFd&) = delete;

  int fd() const { return fd_; }
  std::size_t size() const { return size_; }

 private:
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  int fd_ = -1;
  std::size_t size_ = 0;
};

}  // namespace

std::size_t CheckInputFile(const std::string& path, std::size_t max_bytes, const std::string& what) {
  return CheckedFd(path, max_bytes, what).size();
}

std::string ReadInputFile(const std::string& path, std::size_t max_bytes, const std::string& what) {
  CheckedFd f(path, max_bytes, what);
  std::string data;
  data.resize(f.size());
  std::size_t got = 0;
  // The file may grow or shrink while it is read: read at most max_bytes + 1 to notice growth.
  while (true) {
    if (got == data.size()) {
      if (data.size() > max_bytes) break;
      data.resize(std::min(max_bytes + 1, data.size() + 65536));
    }
    const ssize_t n = ::read(f.fd(), &data[got], data.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(Prefix(what, path) + "read failed (" + std::strerror(errno) + ")");
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  if (got > max_bytes) {
    throw InputError(Prefix(what, path) + "expected at most " + std::to_string(max_bytes) + " bytes (it grew while read)");
  }
  data.resize(got);
  return data;
}

}  // namespace qs
