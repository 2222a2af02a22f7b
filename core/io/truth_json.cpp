#include "core/io/truth_json.h"

#include <nlohmann/json.hpp>

#include "core/geometry/rotation.h"

namespace qs {
namespace {

using nlohmann::json;

json PoseJson(const RigidTransform& X) {
  const EulerZyx e = EulerZyxFromRotation(X.rotation());
  json m = json::array();
  const Eigen::Matrix4d T = X.matrix();
  for (int r = 0; r < 4; ++r) m.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  return {{"position_m", {X.translation().x(), X.translation().y(), X.translation().z()}},
          {"roll_pitch_yaw_rad", {e.roll, e.pitch, e.yaw}},
          {"matrix", m}};
}

json DiskJson(const DiskImage& d) {
  return {{"valid", d.valid},
          {"in_image", d.in_image},
          {"center_px", {d.center_px.x(), d.center_px.y()}},
          {"centroid_px", {d.centroid_px.x(), d.centroid_px.y()}},
          {"radius_px", d.radius_px},
          {"area_px2", d.area_px2},
          {"depth_m", d.depth_m}};
}

json AnglesJson(const HeadAngles& h) {
  return {{"a1_rad", h.head1.pan_rad}, {"tilt1_rad", h.head1.tilt_rad},
          {"a2_rad", h.head2.pan_rad}, {"a3_rad", h.head2.tilt_rad}};
}

}  // namespace

std::string FramePairToJson(const FramePair& pair, const CameraIntrinsics& k, std::uint64_t seed,
                            double landmark_radius_m) {
  json j;
  j["rig"] = RigName(pair.rig);
  j["t_ns"] = pair.t_ns;
  j["seed"] = seed;
  j["intrinsics"] = {{"width_px", k.width_px}, {"height_px", k.height_px}, {"fx_px", k.fx_px},
                     {"fy_px", k.fy_px}, {"cx_px", k.cx_px}, {"cy_px", k.cy_px},
                     {"distortion_k1_k2_p1_p2_k3",
                      {k.distortion.k1, k.distortion.k2, k.distortion.p1, k.distortion.p2, k.distortion.k3}}};
  if (pair.measured) j["heads_measured"] = AnglesJson(*pair.measured);
  if (pair.truth) {
    const FramePairTruth& t = *pair.truth;
    json truth;
    truth["height_m"] = t.height_m;
    truth["depth_m"] = t.depth_m;
    truth["X_WB"] = PoseJson(t.X_WB);
    truth["X_WS"] = PoseJson(t.X_WS);
    truth["X_WC_left"] = PoseJson(t.X_WCl);
    truth["X_WC_right"] = PoseJson(t.X_WCr);
    truth["landmark_radius_m"] = landmark_radius_m;
    truth["landmark_left"] = DiskJson(t.landmark_left);
    truth["landmark_right"] = DiskJson(t.landmark_right);
    if (pair.rig == RigKind::kStereo) truth["disparity_px"] = t.disparity_px;
    if (t.heads) truth["heads"] = AnglesJson(*t.heads);
    j["truth"] = truth;
  }
  return j.dump(2) + "\n";
}

}  // namespace qs
