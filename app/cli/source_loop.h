// The frame sources the CLI commands read (`track --source`, `height --source`, `record
// --source`): one registry with every kind (sim, replay, and the live ones), and one loop over a
// source's pairs that handles a device that is away (FrameTimeout), Ctrl-C and the limits.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "core/config/config.h"
#include "core/frames/frame_pair.h"
#include "core/pipeline/source_registry.h"

namespace CLI {
class App;
}

namespace qs::cli {

// The live-source flags of a command: --cameras, --hid and (calib non-null) --calib.
void AddLiveSourceFlags(CLI::App* command, std::string* cameras, std::string* calib, std::string* hid);

// Registers every source kind the CLI offers into `registry`.
void RegisterCliSources(SourceRegistry* registry);

// --source plus the live-source flags: "cameras" with --cameras A,B and --calib F becomes
// "cameras:A,B;calib=F"; "heads" with --hid H becomes "heads:hid=H;cameras=A,B" (--hid serial=S:
// "heads:serial=S;..."); a spec that already has an argument gets the flags' options added where
// it lacks them. Throws std::invalid_argument naming the flag when a flag does not fit the kind.
std::string ComposeSourceSpec(const std::string& source, const std::string& cameras, const std::string& calib,
                              const std::string& hid);

struct SourceLoopLimits {
  std::int64_t frames = 0;  // stop after this many pairs; 0: no limit
  double duration_s = 0.0;  // stop after this much source time; 0: no limit
  double wait_s = 10.0;     // a live source with no pair for this long (wall time) is an error
};

// Makes the source and calls on_pair for each pair until the source ends, a limit is reached,
// Ctrl-C, or on_pair returns false. Returns 0, or 2 after one line on stderr ("quadsight-cli
// COMMAND: ...") when the source cannot be made, fails, or gives no pair for wait_s.
// on_open (optional) sees the source once it is made, before the first pair (to build a pipeline
// with its stereo_rig()); a std::exception it throws fails the run with its text.
// *interrupted (optional) says whether Ctrl-C ended it.
int ForEachPair(const std::string& command, const SourceSpec& spec, const Config& config,
                const SourceLoopLimits& limits, const std::function<bool(const FramePair&)>& on_pair,
                const std::function<void(const FrameSource&)>& on_open = {}, bool* interrupted = nullptr);

}  // namespace qs::cli
