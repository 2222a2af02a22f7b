#include "core/sim/sim_sources.h"

#include <stdexcept>

#include "core/dynamics/quad_params.h"
#include "core/hw/heads_source.h"
#include "core/sim/simulated_heads.h"
#include "core/sim/simulated_source.h"
#include "core/sim/world.h"

namespace qs {
namespace {

// The kinematic source under another name, for the fallback.
class NamedSource : public FrameSource {
 public:
  NamedSource(std::unique_ptr<FrameSource> inner, std::string note) : inner_(std::move(inner)), note_(std::move(note)) {}
  std::string name() const override { return inner_->name() + " (" + note_ + ")"; }
  RigKind rig() const override { return inner_->rig(); }
  double frame_period_s() const override { return inner_->frame_period_s(); }
  double pacing_period_s() const override { return inner_->pacing_period_s(); }
  std::optional<FramePair> Next() override { return inner_->Next(); }

 private:
  std::unique_ptr<FrameSource> inner_;
  std::string note_;
};

}  // namespace

void RegisterSimulatedSources(SourceRegistry* registry, const std::string& assets_dir) {
  registry->Register("sim", [assets_dir](const SourceSpec& spec, const Config& config) -> std::unique_ptr<FrameSource> {
    if (spec.argument == "kinematic") return std::make_unique<SimulatedFrameSource>(config, spec.rig);
    VisionMode vision = VisionMode::kFused;
    if (!spec.argument.empty() && !ParseVisionMode(spec.argument, &vision)) {
      throw std::invalid_argument("source sim:" + spec.argument +
                                  ": expected sim, sim:stereo, sim:vergence, sim:fused, sim:truth or sim:kinematic");
    }
    QuadParams params;
    try {
      params = QuadParamsByName(config.quadrotor.params, assets_dir);
    } catch (const std::exception& e) {
      return std::make_unique<NamedSource>(std::make_unique<SimulatedFrameSource>(config, spec.rig),
                                           std::string("no dynamics: ") + e.what());
    }
    return std::make_unique<WorldFrameSource>(config, params, spec.rig, vision);
  });
  // heads:hid=sim (the app replaces the kind with hooks that add its hidapi connector).
  RegisterHeadsSource(registry, SimulatedHeadsHooks());
}

}  // namespace qs
