#include "core/pipeline/source_registry.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "core/sim/sim_sources.h"

namespace qs {
namespace {

TEST(SourceSpec, ParsesKindAndArgument) {
  const SourceSpec s = SourceSpec::Parse("replay:/tmp/a:b.qsdb", RigKind::kVergence);
  EXPECT_EQ(s.kind, "replay");
  EXPECT_EQ(s.argument, "/tmp/a:b.qsdb");  // only the first colon separates
  EXPECT_EQ(s.rig, RigKind::kVergence);
  EXPECT_EQ(s.ToString(), "replay:/tmp/a:b.qsdb");
  EXPECT_EQ(SourceSpec::Parse("sim").argument, "");
  EXPECT_THROW(SourceSpec::Parse(":x"), std::invalid_argument);
}

TEST(SourceRegistry, MakesTheRegisteredKindsAndNamesThemForAnUnknownOne) {
  SourceRegistry registry;
  RegisterSimulatedSources(&registry, std::string(QS_SOURCE_DIR) + "/assets");
  ASSERT_EQ(registry.kinds(), (std::vector<std::string>{"heads", "sim"}));  // heads:hid=sim (issue 17)
  Config config;
  config.simulation.camera_rate_hz = 5.0;
  const std::unique_ptr<FrameSource> world = registry.Make(SourceSpec::Parse("sim"), config);
  EXPECT_EQ(world->name(), "sim:hover (stereo), dynamics on fused");
  const std::unique_ptr<FrameSource> kinematic = registry.Make(SourceSpec::Parse("sim:kinematic", RigKind::kVergence), config);
  EXPECT_EQ(kinematic->name(), "sim:hover (vergence), kinematic");
  EXPECT_EQ(kinematic->rig(), RigKind::kVergence);
  EXPECT_DOUBLE_EQ(kinematic->frame_period_s(), 0.2);
  try {
    registry.Make(SourceSpec::Parse("replay:x.qsdb"), config);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown kind 'replay' (known: heads, sim)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(registry.Make(SourceSpec::Parse("sim:lidar"), config), std::invalid_argument);
  // Without the parameter files the kinematic source stands in, and says so.
  SourceRegistry bare;
  RegisterSimulatedSources(&bare, "/no/such/assets");
  const std::unique_ptr<FrameSource> fallback = bare.Make(SourceSpec::Parse("sim"), config);
  EXPECT_NE(fallback->name().find("kinematic (no dynamics:"), std::string::npos) << fallback->name();
  EXPECT_TRUE(fallback->Next().has_value());
}

}  // namespace
}  // namespace qs
