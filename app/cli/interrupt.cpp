#include "app/cli/interrupt.h"

#include <unistd.h>

#include <csignal>
#include <cstring>

#include "core/base/atomic_file.h"

namespace qs::cli {
namespace {

constexpr int kMaxTracked = 32;
constexpr std::size_t kMaxPath = 4096;
volatile std::sig_atomic_t g_requested = 0;
volatile std::sig_atomic_t g_tracked = 0;
char g_paths[kMaxTracked][kMaxPath];
struct sigaction g_previous;

// Only async-signal-safe calls here: unlink and _exit.
extern "C" void QsInterruptScopeOnSigint(int) {
  if (g_requested) {
    for (int i = 0; i < g_tracked; ++i) unlink(g_paths[i]);
    static const char kLine[] = "interrupted (second Ctrl-C): stopped at once, no partial file left\n";
    const ssize_t ignored = write(STDERR_FILENO, kLine, sizeof kLine - 1);
    (void)ignored;
    _exit(kInterruptedExit);
  }
  g_requested = 1;
}

}  // namespace

InterruptScope::InterruptScope() {
  g_requested = 0;
  g_tracked = 0;
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = QsInterruptScopeOnSigint;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, &g_previous);
}

InterruptScope::~InterruptScope() {
  sigaction(SIGINT, &g_previous, nullptr);
  g_tracked = 0;
}

bool InterruptScope::Requested() { return g_requested != 0; }

void InterruptScope::Track(const AtomicFile& file) {
  const int i = g_tracked;
  if (i >= kMaxTracked || file.temporary_path().size() >= kMaxPath) return;
  std::memcpy(g_paths[i], file.temporary_path().c_str(), file.temporary_path().size() + 1);
  g_tracked = i + 1;
}

}  // namespace qs::cli
