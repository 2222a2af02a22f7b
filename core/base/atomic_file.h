// Output files that appear whole or not at all: an AtomicFile writes to a temporary name in the
// same directory ("<name>.tmp-<pid>-<n>") and Commit() renames it over the final name, so a
// crash, an error or Ctrl-C half way never leaves a file cut mid-number, nor replaces an earlier
// good file with a partial one. Destroyed without Commit(), it removes the temporary.
//
// For outputs that belong together (left.png and right.png; a run's CSVs and its summary),
// write all of them first and Commit() them together: CommitAll() renames only when every one
// was written, and a failed write leaves every earlier file as it was.
#pragma once

#include <fstream>
#include <string>
#include <vector>

#include "core/base/input_error.h"

namespace qs {

// An output path that cannot be written is the user's input too: OutputError names the file.
class OutputError : public InputError {
 public:
  using InputError::InputError;
};

class AtomicFile {
 public:
  // Opens the temporary for writing (binary). Throws OutputError when the directory is missing
  // or not writable, or path names a directory.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&&) noexcept;
  AtomicFile& operator=(AtomicFile&&) = delete;

  std::ostream& stream() { return out_; }
  const std::string& path() const { return path_; }
  const std::string& temporary_path() const { return tmp_; }

  // Flushes, fsyncs and closes the temporary (throws OutputError "<path>: write failed ..." on
  // a full disk or an I/O error). Done by Commit(); call it alone to check a write before
  // committing several files together.
  void Finish();
  // Finish() then rename over path. Throws OutputError; afterwards the object is inert.
  void Commit();
  // Removes the temporary (also done by the destructor when not committed).
  void Discard();
  bool committed() const { return committed_; }

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool finished_ = false, committed_ = false;
};

// Finishes every file, then renames them in order; a failure before the renames leaves every
// final name as it was.
void CommitAll(std::vector<AtomicFile*> files);

// Writes bytes to path atomically (AtomicFile + Commit).
void WriteFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace qs
