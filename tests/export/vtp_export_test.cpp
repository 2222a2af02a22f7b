// `export --vtp` read back with VTK's own reader: two polylines (true, estimated), their points
// the session's rig positions, the time and height arrays (UI builds only: VTK).
#include <gtest/gtest.h>
#include <unistd.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

#include <filesystem>

#include "app/cli/session_export.h"
#include "core/record/session_tools.h"
#include "core/sim/sim_sources.h"

namespace qs {
namespace {

TEST(VtpExport, TheTrajectoriesReadBackWithVtksReader) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("qs_vtp_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  SourceRegistry registry;
  RegisterSimulatedSources(&registry, std::string(QS_SOURCE_DIR) + "/assets");
  RecordOptions o;
  o.source = SourceSpec::Parse("sim:kinematic");
  o.duration_s = 1.0;
  o.writer.frames = FrameEncoding::Parse("none");
  o.pipeline.dense_disparity = false;
  RecordSession((dir / "s.qsdb").string(), registry, Config{}, o);
  SessionReader session((dir / "s.qsdb").string());
  const SessionOverview overview = ReadOverview(session);
  ASSERT_GE(overview.points.size(), 25u);
  const std::string vtp = (dir / "t.vtp").string();
  ASSERT_EQ(ExportVtp(session, vtp), "");
  EXPECT_FALSE(fs::exists(vtp + ".partial"));

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(vtp.c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  ASSERT_NE(poly, nullptr);
  EXPECT_EQ(poly->GetNumberOfLines(), 2);
  std::size_t n_true = 0, n_est = 0;
  for (const auto& p : overview.points) {
    n_true += p.p_WS_true.has_value();
    n_est += p.p_WS_estimated.has_value();
  }
  EXPECT_EQ(poly->GetNumberOfPoints(), static_cast<vtkIdType>(n_true + n_est));
  ASSERT_NE(poly->GetPointData()->GetArray("t_s"), nullptr);
  ASSERT_NE(poly->GetPointData()->GetArray("h_m"), nullptr);
  ASSERT_NE(poly->GetCellData()->GetArray("trajectory"), nullptr);
  // The first true point is the first frame's true rig position.
  double xyz[3];
  poly->GetPoint(0, xyz);
  const Eigen::Vector3d p0 = *overview.points.front().p_WS_true;
  EXPECT_DOUBLE_EQ(xyz[0], p0.x());
  EXPECT_DOUBLE_EQ(xyz[2], p0.z());
  EXPECT_GT(xyz[2], 0.3);  // a height, not a placeholder
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qs
