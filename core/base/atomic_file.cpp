#include "core/base/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace qs {
namespace {

std::atomic<unsigned> g_counter{0};

std::string TemporaryFor(const std::string& path) {
  return path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter.fetch_add(1));
}

void SyncFile(const std::string& tmp, const std::string& path) {
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw OutputError(path + ": write failed (" + std::strerror(errno) + ")");
  const int rc = ::fsync(fd);
  const int e = errno;
  ::close(fd);
  if (rc != 0 && e != EINVAL) throw OutputError(path + ": write failed (" + std::strerror(e) + ")");
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  if (path_.empty()) throw OutputError("output: expected a file name, got an empty one");
  struct stat st {};
  if (::stat(path_.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    throw OutputError(path_ + ": expected a file to write, got a directory");
  }
  tmp_ = TemporaryFor(path_);
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) {
    const int e = errno;
    throw OutputError(path_ + ": cannot write (" + std::string(e ? std::strerror(e) : "open failed") + ")");
  }
}

AtomicFile::AtomicFile(AtomicFile&& o) noexcept
    : path_(std::move(o.path_)), tmp_(std::move(o.tmp_)), out_(std::move(o.out_)),
      finished_(o.finished_), committed_(o.committed_) {
  o.tmp_.clear();  // inert
}

AtomicFile::~AtomicFile() { Discard(); }

void AtomicFile::Finish() {
  if (finished_ || committed_) return;
  if (tmp_.empty()) throw OutputError(path_ + ": not written (the output was discarded)");
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) throw OutputError(path_ + ": write failed (disk full or I/O error)");
  SyncFile(tmp_, path_);
  finished_ = true;
}

void AtomicFile::Commit() {
  if (committed_) return;
  if (tmp_.empty()) throw OutputError(path_ + ": not written (the output was discarded)");
  Finish();
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    throw OutputError(path_ + ": cannot replace (" + std::strerror(errno) + ")");
  }
  committed_ = true;
}

void AtomicFile::Discard() {
  if (committed_ || tmp_.empty()) return;
  if (out_.is_open()) out_.close();
  std::remove(tmp_.c_str());
  tmp_.clear();  // inert
}

void CommitAll(std::vector<AtomicFile*> files) {
  for (AtomicFile* f : files) f->Finish();
  for (AtomicFile* f : files) f->Commit();
}

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  AtomicFile f(path);
  f.stream().write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  f.Commit();
}

}  // namespace qs
