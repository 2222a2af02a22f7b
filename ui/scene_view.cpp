#include "ui/scene_view.h"

// GLEW (through VTK's header) before anything that could include GL.
#include <vtk_glew.h>

#include <imgui.h>
#include <vtkActor.h>
#include <vtkAxesActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDiskSource.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPlaneSource.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkSphereSource.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <fstream>
#include <sstream>

#include "ui/gl_util.h"

namespace qs::ui {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A minimal OBJ reader: `v x y z`, `f i j k ...` (1-based, `i/t/n` forms allowed), `g name`.
// Cells get an RGB colour per group (frame, rotors, rig, anything else).
vtkSmartPointer<vtkPolyData> ReadObj(const std::string& path, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = "cannot read " + path;
    return nullptr;
  }
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetNumberOfComponents(3);
  unsigned char color[3] = {70, 72, 80};
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ss(line);
    std::string tag;
    ss >> tag;
    if (tag == "v") {
      double x = 0, y = 0, z = 0;
      ss >> x >> y >> z;
      points->InsertNextPoint(x, y, z);
    } else if (tag == "g") {
      std::string name;
      ss >> name;
      const unsigned char frame[3] = {70, 72, 80}, rotors[3] = {150, 190, 230}, rig[3] = {40, 40, 44};
      const unsigned char* c = name == "rotors" ? rotors : name == "rig" ? rig : frame;
      std::copy(c, c + 3, color);
    } else if (tag == "f") {
      std::vector<vtkIdType> ids;
      std::string tok;
      while (ss >> tok) {
        const long i = std::strtol(tok.c_str(), nullptr, 10);
        if (i < 1 || i > points->GetNumberOfPoints()) {
          *error = path + ":" + std::to_string(line_no) + ": face index out of range";
          return nullptr;
        }
        ids.push_back(static_cast<vtkIdType>(i - 1));
      }
      if (ids.size() >= 3) {
        polys->InsertNextCell(static_cast<vtkIdType>(ids.size()), ids.data());
        colors->InsertNextTypedTuple(color);
      }
    }
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  poly->GetCellData()->SetScalars(colors);
  return poly;
}

vtkSmartPointer<vtkActor> LineActor(vtkPolyData* data, double r, double g, double b, float width) {
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(data);
  mapper->ScalarVisibilityOff();
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(r, g, b);
  actor->GetProperty()->SetLineWidth(width);
  actor->GetProperty()->LightingOff();
  return actor;
}

void SetPolyline(vtkPolyData* data, const std::vector<Eigen::Vector3d>& pts) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto lines = vtkSmartPointer<vtkCellArray>::New();
  for (const Eigen::Vector3d& p : pts) points->InsertNextPoint(p.x(), p.y(), p.z());
  if (pts.size() >= 2) {
    lines->InsertNextCell(static_cast<vtkIdType>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) lines->InsertCellPoint(static_cast<vtkIdType>(i));
  }
  data->SetPoints(points);
  data->SetLines(lines);
  data->Modified();
}

// Line segments (pairs of points).
void SetSegments(vtkPolyData* data, const std::vector<Eigen::Vector3d>& pairs) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto lines = vtkSmartPointer<vtkCellArray>::New();
  for (std::size_t i = 0; i + 1 < pairs.size(); i += 2) {
    const vtkIdType a = points->InsertNextPoint(pairs[i].x(), pairs[i].y(), pairs[i].z());
    const vtkIdType b = points->InsertNextPoint(pairs[i + 1].x(), pairs[i + 1].y(), pairs[i + 1].z());
    const vtkIdType ids[2] = {a, b};
    lines->InsertNextCell(2, ids);
  }
  data->SetPoints(points);
  data->SetLines(lines);
  data->Modified();
}

// Where the ray from p along d meets the floor z = 0; a point `fallback_m` along it if it never does.
Eigen::Vector3d ToFloor(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double fallback_m = 0.5) {
  if (d.z() < -1e-9) return p + d * (-p.z() / d.z());
  return p + d.normalized() * fallback_m;
}

}  // namespace

struct SceneView::Impl {
  Config config;
  CameraIntrinsics camera;
  std::string mesh_error;
  vtkSmartPointer<vtkGenericOpenGLRenderWindow> window;
  vtkSmartPointer<vtkRenderer> renderer;
  vtkSmartPointer<vtkActor> quad, landmark, estimate_marker;
  vtkSmartPointer<vtkPolyData> true_path, est_path, frusta, rays, rec_true_path, rec_est_path;
  vtkSmartPointer<vtkActor> rec_marker;
  std::shared_ptr<const SessionOverview> recorded;
  vtkSmartPointer<vtkActor> rays_actor;
  vtkSmartPointer<vtkDiskSource> disk;
  RenderTarget target;
  bool initialized = false;
  bool dirty = true;
  // Orbit camera about target: azimuth and elevation (rad), distance (m).
  double azimuth = -2.3, elevation = 0.45, distance = 4.6;
  Eigen::Vector3d target_W{0.0, 0.0, 0.6};
  bool follow = true;
  bool dragging[3] = {false, false, false};
  // History.
  std::deque<Eigen::Vector3d> true_pts, est_pts;
  double last_t = -1.0;
  std::int64_t shown_frame = -2, shown_t_ns = -1;
  Eigen::Vector3d craft_W = Eigen::Vector3d::Zero();

  void Build(const std::string& mesh_path) {
    renderer = vtkSmartPointer<vtkRenderer>::New();
    renderer->SetBackground(0.10, 0.11, 0.13);
    renderer->SetBackground2(0.22, 0.24, 0.28);
    renderer->GradientBackgroundOn();
    renderer->SetBackgroundAlpha(1.0);

    // Floor and grid.
    vtkNew<vtkPlaneSource> floor;
    floor->SetOrigin(-3, -3, 0);
    floor->SetPoint1(3, -3, 0);
    floor->SetPoint2(-3, 3, 0);
    floor->SetResolution(12, 12);
    auto floor_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    floor_mapper->SetInputConnection(floor->GetOutputPort());
    auto floor_actor = vtkSmartPointer<vtkActor>::New();
    floor_actor->SetMapper(floor_mapper);
    floor_actor->GetProperty()->SetColor(0.33, 0.30, 0.27);
    floor_actor->GetProperty()->SetAmbient(0.4);
    renderer->AddActor(floor_actor);
    auto grid_actor = vtkSmartPointer<vtkActor>::New();
    auto grid_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    grid_mapper->SetInputConnection(floor->GetOutputPort());
    grid_actor->SetMapper(grid_mapper);
    grid_actor->GetProperty()->SetRepresentationToWireframe();
    grid_actor->GetProperty()->SetColor(0.5, 0.48, 0.45);
    grid_actor->GetProperty()->LightingOff();
    grid_actor->SetPosition(0, 0, 0.001);
    renderer->AddActor(grid_actor);

    // Landmark.
    disk = vtkSmartPointer<vtkDiskSource>::New();
    disk->SetInnerRadius(0.0);
    disk->SetCircumferentialResolution(64);
    auto disk_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    disk_mapper->SetInputConnection(disk->GetOutputPort());
    landmark = vtkSmartPointer<vtkActor>::New();
    landmark->SetMapper(disk_mapper);
    landmark->GetProperty()->SetColor(0.85, 0.1, 0.1);
    landmark->GetProperty()->LightingOff();
    renderer->AddActor(landmark);

    vtkNew<vtkAxesActor> axes;
    axes->SetTotalLength(0.3, 0.3, 0.3);
    axes->AxisLabelsOff();
    axes->SetShaftTypeToLine();
    renderer->AddActor(axes);

    // Quadrotor.
    vtkSmartPointer<vtkPolyData> mesh = ReadObj(mesh_path, &mesh_error);
    auto quad_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    if (mesh) {
      quad_mapper->SetInputData(mesh);
      quad_mapper->SetScalarModeToUseCellData();
      quad_mapper->ScalarVisibilityOn();
    } else {
      vtkNew<vtkSphereSource> blob;
      blob->SetRadius(0.1);
      quad_mapper->SetInputConnection(blob->GetOutputPort());
    }
    quad = vtkSmartPointer<vtkActor>::New();
    quad->SetMapper(quad_mapper);
    renderer->AddActor(quad);

    true_path = vtkSmartPointer<vtkPolyData>::New();
    est_path = vtkSmartPointer<vtkPolyData>::New();
    frusta = vtkSmartPointer<vtkPolyData>::New();
    rays = vtkSmartPointer<vtkPolyData>::New();
    rec_true_path = vtkSmartPointer<vtkPolyData>::New();
    rec_est_path = vtkSmartPointer<vtkPolyData>::New();
    renderer->AddActor(LineActor(rec_true_path, 0.22, 0.55, 0.30, 1.0f));
    renderer->AddActor(LineActor(rec_est_path, 0.62, 0.42, 0.20, 1.0f));
    renderer->AddActor(LineActor(true_path, 0.3, 0.95, 0.4, 2.0f));
    renderer->AddActor(LineActor(est_path, 1.0, 0.6, 0.15, 2.0f));
    renderer->AddActor(LineActor(frusta, 0.35, 0.8, 1.0, 1.0f));
    rays_actor = LineActor(rays, 1.0, 0.9, 0.2, 1.5f);
    renderer->AddActor(rays_actor);

    vtkNew<vtkSphereSource> marker;
    marker->SetRadius(0.025);
    auto marker_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    marker_mapper->SetInputConnection(marker->GetOutputPort());
    estimate_marker = vtkSmartPointer<vtkActor>::New();
    estimate_marker->SetMapper(marker_mapper);
    estimate_marker->GetProperty()->SetColor(1.0, 0.6, 0.15);
    estimate_marker->VisibilityOff();
    renderer->AddActor(estimate_marker);
    vtkNew<vtkSphereSource> rec_sphere;
    rec_sphere->SetRadius(0.045);
    auto rec_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    rec_mapper->SetInputConnection(rec_sphere->GetOutputPort());
    rec_marker = vtkSmartPointer<vtkActor>::New();
    rec_marker->SetMapper(rec_mapper);
    rec_marker->GetProperty()->SetColor(0.95, 0.95, 0.95);
        rec_marker->VisibilityOff();
    renderer->AddActor(rec_marker);

    window = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
    window->SetMultiSamples(0);
    // Lines wider than 1 px straight through glLineWidth (the context is not forward-compatible).
    window->SetForceMaximumHardwareLineWidth(8.0f);
    window->SetFrameBlitModeToBlitToCurrent();
    window->SetIsDirect(1);
    window->SetSupportsOpenGL(1);
    window->SetIsCurrent(true);
    window->SetReadyForRendering(true);
    window->SetMapped(1);
    window->AddRenderer(renderer);
    SetLandmark();
  }

  void SetLandmark() {
    disk->SetOuterRadius(config.landmark.radius_m);
    landmark->SetPosition(config.landmark.position_m[0], config.landmark.position_m[1], 0.002);
    camera = config.camera.ToIntrinsics();
    dirty = true;
  }

  void UpdateCamera() {
    if (follow) target_W = Eigen::Vector3d(0.5 * craft_W.x(), 0.5 * craft_W.y(), 0.6 * craft_W.z());
    vtkCamera* cam = renderer->GetActiveCamera();
    const Eigen::Vector3d eye = target_W + distance * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                                                      std::cos(elevation) * std::sin(azimuth),
                                                                      std::sin(elevation));
    cam->SetFocalPoint(target_W.x(), target_W.y(), target_W.z());
    cam->SetPosition(eye.x(), eye.y(), eye.z());
    cam->SetViewUp(0, 0, 1);
    cam->SetViewAngle(40);
    renderer->ResetCameraClippingRange();
  }

  // The recorded marker at the overview's point at or before t_ns (the true position, else the
  // estimated one).
  void PlaceRecordedMarker(std::int64_t t_ns) {
    if (!recorded || recorded->points.empty()) {
      rec_marker->VisibilityOff();
      return;
    }
    const auto& pts = recorded->points;
    auto it = std::upper_bound(pts.begin(), pts.end(), t_ns,
                               [](std::int64_t t, const SessionOverview::Point& p) { return t < p.t_ns; });
    if (it != pts.begin()) --it;
    const std::optional<Eigen::Vector3d>& p = it->p_WS_true ? it->p_WS_true : it->p_WS_estimated;
    if (p) {
      rec_marker->SetPosition(p->x(), p->y(), p->z());
      rec_marker->VisibilityOn();
    } else {
      rec_marker->VisibilityOff();
    }
  }

  void UpdateFrame(const PipelineSnapshot& s) {
    PlaceRecordedMarker(s.t_ns);
    dirty = true;
    if (!s.truth) return;
    const FramePairTruth& t = *s.truth;
    // Body pose of the mesh.
    vtkNew<vtkMatrix4x4> m;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) m->SetElement(r, c, t.X_WB.rotation()(r, c));
      m->SetElement(r, 3, t.X_WB.translation()(r));
    }
    quad->SetUserMatrix(m);
    craft_W = t.X_WB.translation();

    // Frusta to the floor and the rays through the tracked centroids.
    std::vector<Eigen::Vector3d> frustum_pts, ray_pts;
    const RigidTransform* cams[2] = {&t.X_WCl, &t.X_WCr};
    const CameraTrack* tracks[2] = {&s.track_left, &s.track_right};
    const double w = camera.width_px, h = camera.height_px;
    const double corners[4][2] = {{-0.5, -0.5}, {w - 0.5, -0.5}, {w - 0.5, h - 0.5}, {-0.5, h - 0.5}};
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector3d p = cams[i]->translation();
      const Eigen::Matrix3d& R = cams[i]->rotation();
      auto dir = [&](double u, double v) {
        return Eigen::Vector3d(R * Eigen::Vector3d((u - camera.cx_px) / camera.fx_px, (v - camera.cy_px) / camera.fy_px, 1.0));
      };
      Eigen::Vector3d floor_pts[4];
      for (int k = 0; k < 4; ++k) {
        floor_pts[k] = ToFloor(p, dir(corners[k][0], corners[k][1]));
        frustum_pts.push_back(p);
        frustum_pts.push_back(floor_pts[k]);
      }
      for (int k = 0; k < 4; ++k) {
        frustum_pts.push_back(floor_pts[k] + Eigen::Vector3d(0, 0, 0.003));
        frustum_pts.push_back(floor_pts[(k + 1) % 4] + Eigen::Vector3d(0, 0, 0.003));
      }
      if (tracks[i]->result.found) {
        const auto& c = tracks[i]->result.landmark.centroid_px;
        ray_pts.push_back(p);
        ray_pts.push_back(ToFloor(p, dir(c.x(), c.y())));
      }
    }
    SetSegments(frusta, frustum_pts);
    SetSegments(rays, ray_pts);
    if (s.rig == RigKind::kVergence) {
      rays_actor->GetProperty()->SetColor(1.0, 0.3, 0.9);  // the vergence rays: magenta
    } else {
      rays_actor->GetProperty()->SetColor(1.0, 0.9, 0.2);
    }
    dirty = true;
  }

  void Render(int w, int h) {
    target.Resize(w, h);
    if (!initialized) {
      window->InitializeFromCurrentContext();
      initialized = true;
    }
    UpdateCamera();
    window->SetSize(w, h);
    target.Bind();
    window->Render();
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    dirty = false;
  }
};

SceneView::SceneView(const Config& config, const std::string& mesh_path) : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->Build(mesh_path);
}

SceneView::~SceneView() {
  if (impl_->window) impl_->window->Finalize();
}

const std::string& SceneView::mesh_error() const { return impl_->mesh_error; }

void SceneView::SetConfig(const Config& config) {
  impl_->config = config;
  impl_->SetLandmark();
}

void SceneView::Clear() {
  Impl& m = *impl_;
  m.true_pts.clear();
  m.est_pts.clear();
  SetPolyline(m.true_path, {});
  SetPolyline(m.est_path, {});
  m.dirty = true;
}

void SceneView::SetRecorded(std::shared_ptr<const SessionOverview> overview) {
  Impl& m = *impl_;
  std::vector<Eigen::Vector3d> true_W, est_W;
  if (overview) {
    for (const SessionOverview::Point& p : overview->points) {
      if (p.p_WS_true) true_W.push_back(*p.p_WS_true);
      if (p.p_WS_estimated) est_W.push_back(*p.p_WS_estimated);
    }
  }
  SetPolyline(m.rec_true_path, true_W);
  SetPolyline(m.rec_est_path, est_W);
  m.recorded = std::move(overview);
  m.shown_frame = -2;  // place the marker at the next Draw
  if (!m.recorded) m.rec_marker->VisibilityOff();
  m.dirty = true;
}

void SceneView::Add(const std::vector<HistorySample>& samples) {
  Impl& m = *impl_;
  if (samples.empty()) return;
  for (const HistorySample& s : samples) {
    if (s.t_s < m.last_t) {
      m.true_pts.clear();
      m.est_pts.clear();
    }
    m.last_t = s.t_s;
    if (s.has_truth) m.true_pts.push_back(s.p_WS_true);
    if (s.p_WS_estimated) m.est_pts.push_back(*s.p_WS_estimated);
  }
  const std::size_t keep = 3000;
  while (m.true_pts.size() > keep) m.true_pts.pop_front();
  while (m.est_pts.size() > keep) m.est_pts.pop_front();
  SetPolyline(m.true_path, std::vector<Eigen::Vector3d>(m.true_pts.begin(), m.true_pts.end()));
  SetPolyline(m.est_path, std::vector<Eigen::Vector3d>(m.est_pts.begin(), m.est_pts.end()));
  const std::optional<Eigen::Vector3d>& last_est = samples.back().p_WS_estimated;
  if (last_est) {
    m.estimate_marker->SetPosition(last_est->x(), last_est->y(), last_est->z());
    m.estimate_marker->VisibilityOn();
  } else {
    m.estimate_marker->VisibilityOff();
  }
  m.dirty = true;
}

void SceneView::Draw(const PipelineSnapshot* s) {
  Impl& m = *impl_;
  if (s && (s->frame_index != m.shown_frame || s->t_ns != m.shown_t_ns)) {
    m.UpdateFrame(*s);
    m.shown_frame = s->frame_index;
    m.shown_t_ns = s->t_ns;
  }
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const int w = std::max(16, static_cast<int>(avail.x)), h = std::max(16, static_cast<int>(avail.y));

  // Mouse, only when ImGui does not want it and the pointer is over the view.
  ImGuiIO& io = ImGui::GetIO();
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const bool inside = io.MousePos.x >= p0.x && io.MousePos.y >= p0.y && io.MousePos.x < p0.x + w && io.MousePos.y < p0.y + h;
  if (!io.WantCaptureMouse) {
    for (int b = 0; b < 3; ++b) {
      if (io.MouseClicked[b] && inside) m.dragging[b] = true;
      if (!io.MouseDown[b]) m.dragging[b] = false;
    }
    if (m.dragging[0] && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      m.azimuth -= 0.008 * io.MouseDelta.x;
      m.elevation = std::clamp(m.elevation + 0.008 * io.MouseDelta.y, -0.1, 1.5);
      m.dirty = true;
    }
    if (m.dragging[1] && io.MouseDelta.y != 0) {
      m.distance = std::clamp(m.distance * std::exp(0.01 * io.MouseDelta.y), 0.3, 30.0);
      m.dirty = true;
    }
    if (m.dragging[2] && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      m.follow = false;
      const Eigen::Vector3d right(-std::sin(m.azimuth), std::cos(m.azimuth), 0.0);
      m.target_W += 0.002 * m.distance * (right * io.MouseDelta.x + Eigen::Vector3d(0, 0, io.MouseDelta.y));
      m.dirty = true;
    }
    if (inside && io.MouseWheel != 0) {
      m.distance = std::clamp(m.distance * std::exp(-0.12 * io.MouseWheel), 0.3, 30.0);
      m.dirty = true;
    }
  } else {
    m.dragging[0] = m.dragging[1] = m.dragging[2] = false;
  }

  if (m.dirty || m.target.width() != w || m.target.height() != h) m.Render(w, h);
  // The framebuffer's first row is the bottom of the picture: flip with the UVs.
  ImGui::Image(m.target.imgui_id(), ImVec2(static_cast<float>(w), static_cast<float>(h)), ImVec2(0, 1), ImVec2(1, 0));
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddText(ImVec2(p0.x + 6, p0.y + 4), IM_COL32(80, 240, 100, 255), "true path");
  dl->AddText(ImVec2(p0.x + 80, p0.y + 4), IM_COL32(255, 150, 40, 255), "estimated");
  dl->AddText(ImVec2(p0.x + 160, p0.y + 4), IM_COL32(90, 200, 255, 255), "frusta");
  dl->AddText(ImVec2(p0.x + 214, p0.y + 4), s && s->rig == RigKind::kVergence ? IM_COL32(255, 80, 230, 255) : IM_COL32(255, 230, 50, 255),
              s && s->rig == RigKind::kVergence ? "vergence rays" : "rays");
  if (m.recorded) dl->AddText(ImVec2(p0.x + 6, p0.y + 20), IM_COL32(150, 170, 150, 255), "thin: recorded session, white dot: its frame");
  dl->AddText(ImVec2(p0.x + 6, p0.y + h - 18), IM_COL32(170, 170, 170, 255), "drag: orbit, right/wheel: zoom, middle: pan");

  // The toolbar: its own window, so the view itself never takes the mouse from ImGui.
  ImGui::SetNextWindowPos(ImVec2(p0.x + w - 4, p0.y + h - 4), ImGuiCond_Always, ImVec2(1, 1));
  ImGui::SetNextWindowBgAlpha(0.6f);
  ImGui::Begin("##3d toolbar", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings |
                   ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav);
  if (ImGui::Checkbox("follow", &m.follow)) m.dirty = true;
  ImGui::SameLine();
  if (ImGui::SmallButton("reset")) {
    m.azimuth = -2.3, m.elevation = 0.45, m.distance = 4.6, m.follow = true;
    m.dirty = true;
  }
  ImGui::End();
}

}  // namespace qs::ui
