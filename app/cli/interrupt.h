// Ctrl-C for the long-running commands (fly, sweep, the --source loops): the first SIGINT asks
// the loop to stop after the frame it is on (Requested() turns true), the command then writes
// complete files for what it has, says "interrupted after ..." in one line and exits 130
// (kInterruptedExit); a second SIGINT ends the process at once, after removing the temporaries
// of the AtomicFiles it was told about, so that only complete files (or none) are left.
//
// One InterruptScope at a time (a command's run); it restores the previous handler when it ends.
#pragma once

#include <string>

namespace qs {
class AtomicFile;
}

namespace qs::cli {

constexpr int kInterruptedExit = 130;  // 128 + SIGINT, as shells report it

class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

  // True once a SIGINT arrived in this scope.
  static bool Requested();
  // A second SIGINT removes this file's temporary before ending the process (at most 32 files).
  void Track(const AtomicFile& file);
};

}  // namespace qs::cli
