// SourceRegistry: the one factory of frame sources, keyed by a source specification as the CLI
// and the GUI write it (DESIGN.md, Sources): "sim" (the default), later "cameras", "heads",
// "videos:L,R", "replay:F.qsdb". Each layer that provides sources registers its kinds at start-up
// (core/sim: RegisterSimulatedSources in core/sim/sim_sources.h); the station runner and the CLI
// only ask the registry, so a new kind of source needs no change to them.
//
// Throws: Parse() and Make() throw std::invalid_argument naming the kinds registered for an
// unknown kind, and whatever the kind's factory throws for a bad argument or config.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/config/config.h"
#include "core/frames/frame_source.h"

namespace qs {

struct SourceSpec {
  std::string kind = "sim";  // "sim", "replay", "cameras", ...
  std::string argument;      // after the colon: a file, devices ("" for sim)
  RigKind rig = RigKind::kStereo;

  // "sim", "replay:F.qsdb", "videos:a.mp4,b.mp4": kind before the first colon.
  static SourceSpec Parse(const std::string& text, RigKind rig = RigKind::kStereo);
  std::string ToString() const;
  bool operator==(const SourceSpec& o) const { return kind == o.kind && argument == o.argument && rig == o.rig; }
  bool operator!=(const SourceSpec& o) const { return !(*this == o); }
};

using SourceFactory = std::function<std::unique_ptr<FrameSource>(const SourceSpec& spec, const Config& config)>;

class SourceRegistry {
 public:
  void Register(const std::string& kind, SourceFactory factory);  // replaces a kind's factory
  std::unique_ptr<FrameSource> Make(const SourceSpec& spec, const Config& config) const;
  std::vector<std::string> kinds() const;

 private:
  std::map<std::string, SourceFactory> factories_;
};

}  // namespace qs
