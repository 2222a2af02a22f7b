// `export --vtp`: the session's true and estimated rig trajectories as two polylines of one
// vtkPolyData (cell data "trajectory": 0 true, 1 estimated; point data "t_s" and "h_m"), written
// by vtkXMLPolyDataWriter (binary, zlib-compressed) to a temporary name and renamed when whole.
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyLine.h>
#include <vtkXMLPolyDataWriter.h>

#include <filesystem>

#include "app/cli/session_export.h"
#include "core/record/session_tools.h"

namespace qs::cli {

std::string ExportVtp(const SessionReader& session, const std::string& path) {
  const SessionOverview o = ReadOverview(session);
  const std::int64_t t0 = o.frame_t_ns.empty() ? 0 : o.frame_t_ns.front();
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();  // metres to the last bit, as the session has them
  vtkNew<vtkCellArray> lines;
  vtkNew<vtkDoubleArray> t_s, h_m;
  t_s->SetName("t_s");
  h_m->SetName("h_m");
  vtkNew<vtkIntArray> which;
  which->SetName("trajectory");
  for (int k = 0; k < 2; ++k) {
    std::vector<vtkIdType> ids;
    for (const SessionOverview::Point& p : o.points) {
      const std::optional<Eigen::Vector3d>& q = k == 0 ? p.p_WS_true : p.p_WS_estimated;
      if (!q) continue;
      ids.push_back(points->InsertNextPoint(q->x(), q->y(), q->z()));
      t_s->InsertNextValue(1e-9 * static_cast<double>(p.t_ns - t0));
      h_m->InsertNextValue(q->z());
    }
    if (ids.size() < 2) continue;
    lines->InsertNextCell(static_cast<vtkIdType>(ids.size()), ids.data());
    which->InsertNextValue(k);
  }
  if (lines->GetNumberOfCells() == 0) return path + ": the session has no trajectory to export (fewer than two positions)";
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetLines(lines);
  poly->GetPointData()->AddArray(t_s);
  poly->GetPointData()->AddArray(h_m);
  poly->GetCellData()->AddArray(which);
  const std::string tmp = path + ".partial";
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetFileName(tmp.c_str());
  writer->SetInputData(poly);
  writer->SetDataModeToBinary();
  if (writer->Write() != 1) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    return path + ": cannot write the file";
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return path + ": " + ec.message();
  return "";
}

}  // namespace qs::cli
