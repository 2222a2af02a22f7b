// The simulated sources' entry in the SourceRegistry (core/pipeline/source_registry.h): kind
// "sim" makes the closed-loop world (WorldFrameSource, world.h) flying the config's scenario on
// the fused estimate with the config's quadrotor parameter set from assets_dir/quadrotor; when
// that set cannot be loaded, the kinematic SimulatedFrameSource stands in and its name says so.
// The spec's argument may name a vision mode ("sim:stereo"; default fused) or "kinematic".
// It also registers the kind "heads" with the simulator's hooks only (heads:hid=sim, alone or
// with cameras=; core/sim/simulated_heads.h): a program with real HID devices registers "heads"
// again with SimulatedHeadsHooks() plus its hidapi connector (RegisterHeadsSource in
// core/hw/heads_source.h).
#pragma once

#include <string>

#include "core/pipeline/source_registry.h"

namespace qs {

void RegisterSimulatedSources(SourceRegistry* registry, const std::string& assets_dir);

}  // namespace qs
