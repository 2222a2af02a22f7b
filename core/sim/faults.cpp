#include "core/sim/faults.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace qs {
namespace {

struct KindInfo {
  FaultKind kind;
  const char* name;
  FaultTarget target;
  double magnitude;
};

const KindInfo kKinds[] = {
    {FaultKind::kFrameDrop, "frame_drop", FaultTarget::kLeft, 0.0},
    {FaultKind::kFrameFreeze, "frame_freeze", FaultTarget::kLeft, 0.0},
    {FaultKind::kCameraDark, "camera_dark", FaultTarget::kLeft, 0.03},
    {FaultKind::kCameraSaturated, "camera_saturated", FaultTarget::kLeft, 8.0},
    {FaultKind::kServoStuck, "servo_stuck", FaultTarget::kHead1, 0.0},
    {FaultKind::kServoSlip, "servo_slip", FaultTarget::kHead1, 0.2},
    {FaultKind::kEncoderGlitch, "encoder_glitch", FaultTarget::kHead1, 0.39},
    {FaultKind::kOcclusion, "occlusion", FaultTarget::kAll, 1.6},
    {FaultKind::kSecondLandmark, "second_landmark", FaultTarget::kAll, 0.25},
    {FaultKind::kLightingJump, "lighting_jump", FaultTarget::kAll, 0.5},
    {FaultKind::kAttitudeLoss, "attitude_loss", FaultTarget::kNone, 0.0},
};

const KindInfo& Info(FaultKind k) {
  for (const KindInfo& i : kKinds)
    if (i.kind == k) return i;
  return kKinds[0];
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

// A finite number, the whole of s, or nullopt.
std::optional<double> Number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string Num(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

}  // namespace

const char* FaultKindName(FaultKind k) { return Info(k).name; }

const std::vector<FaultKind>& AllFaultKinds() {
  static const std::vector<FaultKind> all = [] {
    std::vector<FaultKind> v;
    for (const KindInfo& i : kKinds) v.push_back(i.kind);
    return v;
  }();
  return all;
}

std::optional<FaultKind> ParseFaultKind(const std::string& s) {
  for (const KindInfo& i : kKinds)
    if (s == i.name) return i.kind;
  return std::nullopt;
}

const char* FaultTargetName(FaultTarget t) {
  switch (t) {
    case FaultTarget::kLeft: return "left";
    case FaultTarget::kRight: return "right";
    case FaultTarget::kHead1: return "head1";
    case FaultTarget::kHead2: return "head2";
    case FaultTarget::kAll: return "all";
    case FaultTarget::kNone: return "none";
  }
  return "?";
}

double DefaultMagnitude(FaultKind k) { return Info(k).magnitude; }
FaultTarget DefaultTarget(FaultKind k) { return Info(k).target; }

bool Fault::HitsCamera(RigKind rig, int camera) const {
  switch (target) {
    case FaultTarget::kAll: return true;
    case FaultTarget::kLeft: return rig == RigKind::kStereo && camera == 0;
    case FaultTarget::kRight: return rig == RigKind::kStereo && camera == 1;
    case FaultTarget::kHead1: return rig == RigKind::kVergence && camera == 0;
    case FaultTarget::kHead2: return rig == RigKind::kVergence && camera == 1;
    case FaultTarget::kNone: return false;
  }
  return false;
}

std::string Fault::ToString() const {
  std::string s = std::string(FaultKindName(kind)) + "@" + Num(start_s) + "+" + Num(duration_s);
  if (target != FaultTarget::kNone) s += std::string(":") + FaultTargetName(target);
  if (DefaultMagnitude(kind) != 0.0) s += "=" + Num(magnitude);
  return s;
}

Fault ParseFault(const std::string& raw) {
  const std::string spec = Trim(raw);
  const std::string expected = "expected KIND@START[+DURATION][:TARGET][=MAGNITUDE], e.g. frame_freeze@2+1:left";
  auto fail = [&](const std::string& why) {
    throw std::invalid_argument("fault '" + spec + "': " + why);
  };
  const auto at = spec.find('@');
  if (at == std::string::npos) fail(expected);
  const std::string kind_name = spec.substr(0, at);
  const std::optional<FaultKind> kind = ParseFaultKind(kind_name);
  if (!kind) {
    std::string names;
    for (const KindInfo& i : kKinds) names += std::string(names.empty() ? "" : ", ") + i.name;
    fail("expected a kind of " + names);
  }
  Fault f;
  f.kind = *kind;
  f.target = DefaultTarget(f.kind);
  f.magnitude = DefaultMagnitude(f.kind);
  std::string rest = spec.substr(at + 1);
  // =MAGNITUDE, then :TARGET, then +DURATION, from the end.
  if (const auto eq = rest.find('='); eq != std::string::npos) {
    const auto m = Number(rest.substr(eq + 1));
    if (!m || *m <= 0 || *m > 1e3) fail("expected a magnitude in (0, 1000]");
    f.magnitude = *m;
    rest = rest.substr(0, eq);
  }
  if (const auto colon = rest.find(':'); colon != std::string::npos) {
    const std::string t = rest.substr(colon + 1);
    rest = rest.substr(0, colon);
    const bool camera_kind = f.kind == FaultKind::kFrameDrop || f.kind == FaultKind::kFrameFreeze ||
                             f.kind == FaultKind::kCameraDark || f.kind == FaultKind::kCameraSaturated ||
                             f.kind == FaultKind::kLightingJump || f.kind == FaultKind::kOcclusion ||
                             f.kind == FaultKind::kSecondLandmark;
    const bool joint_kind =
        f.kind == FaultKind::kServoStuck || f.kind == FaultKind::kServoSlip || f.kind == FaultKind::kEncoderGlitch;
    bool ok = false;
    for (FaultTarget c : {FaultTarget::kLeft, FaultTarget::kRight, FaultTarget::kHead1, FaultTarget::kHead2, FaultTarget::kAll}) {
      if (t != FaultTargetName(c)) continue;
      const bool head = c == FaultTarget::kHead1 || c == FaultTarget::kHead2;
      if (camera_kind || (joint_kind && head)) {
        f.target = c;
        ok = true;
      }
    }
    if (!ok) {
      fail(joint_kind                ? "expected the target head1 or head2"
           : camera_kind             ? "expected the target left, right, head1, head2 or all"
                                     : "expected no target for this kind");
    }
  }
  std::string start = rest;
  if (const auto plus = rest.find('+'); plus != std::string::npos) {
    start = rest.substr(0, plus);
    const auto d = Number(rest.substr(plus + 1));
    if (!d || *d <= 0 || *d > 86400) fail("expected a duration in (0, 86400] s after '+'");
    f.duration_s = *d;
  }
  const auto s = Number(start);
  if (!s || *s < 0 || *s > 86400) fail("expected a start time in [0, 86400] s after '@'");
  f.start_s = *s;
  return f;
}

void CheckConfigFaults(const Config& config, const std::string& source) {
  try {
    ParseFaults(config.simulation.faults);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source, 0, 0, "simulation.faults", e.what());
  }
}

std::vector<Fault> ParseFaults(const std::string& specs) {
  std::vector<Fault> out;
  std::size_t begin = 0;
  while (begin <= specs.size()) {
    const auto comma = specs.find(',', begin);
    const std::string one = specs.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    if (!Trim(one).empty()) out.push_back(ParseFault(one));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return out;
}

std::string ActiveFaultsText(const std::vector<Fault>& faults, double t_s) {
  std::string s;
  for (const Fault& f : faults) {
    if (!f.ActiveAt(t_s)) continue;
    if (!s.empty()) s += ", ";
    s += FaultKindName(f.kind);
    if (f.target != FaultTarget::kNone) s += std::string(":") + FaultTargetName(f.target);
  }
  return s;
}

LandmarkInImage ProjectFloorDisk(const PinholeCamera& camera, const RigidTransform& X_WC, const Eigen::Vector2d& c_W,
                                 double radius_m) {
  LandmarkInImage out;
  const Eigen::Vector3d p_C = X_WC.inverse() * Eigen::Vector3d(c_W.x(), c_W.y(), 0.0);
  const auto px = camera.Project(p_C);
  if (!px || p_C.z() <= 0) return out;
  out.visible = true;
  out.center_px = cv::Point2d(px->x(), px->y());
  out.radius_px = camera.intrinsics().fx_px * radius_m / p_C.norm();
  return out;
}

void ApplyGain(cv::Mat* bgr, double gain) {
  if (bgr->empty()) return;
  bgr->convertTo(*bgr, -1, gain, 0.0);  // saturate_cast clips to [0, 255]
}

}  // namespace qs
