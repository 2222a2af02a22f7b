#include "core/record/session.h"

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <ctime>
#include <limits>
#include <nlohmann/json.hpp>

namespace qs {
namespace {

using nlohmann::json;

// Reading: every field is looked up through these, so a bad message names its channel and field.
struct In {
  const json& j;
  const char* channel;

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw SessionError(std::string(channel) + ": field '" + field + "': " + what);
  }
  const json& At(const char* key) const {
    const auto it = j.find(key);
    if (it == j.end()) Fail(key, "missing");
    return *it;
  }
  bool Has(const char* key) const { return j.contains(key) && !j.at(key).is_null(); }
  double D(const char* key) const {
    const json& v = At(key);
    if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();  // a non-finite value as written
    if (!v.is_number()) Fail(key, "expected a number");
    return v.get<double>();
  }
  std::int64_t I(const char* key) const {
    const json& v = At(key);
    if (!v.is_number_integer()) Fail(key, "expected an integer");
    return v.get<std::int64_t>();
  }
  bool B(const char* key) const {
    const json& v = At(key);
    if (!v.is_boolean()) Fail(key, "expected true or false");
    return v.get<bool>();
  }
  std::string S(const char* key) const {
    const json& v = At(key);
    if (!v.is_string()) Fail(key, "expected a string");
    return v.get<std::string>();
  }
  template <int N>
  Eigen::Matrix<double, N, 1> V(const char* key) const {
    const json& v = At(key);
    if (!v.is_array() || v.size() != N) Fail(key, "expected " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) {
      if (!v[static_cast<std::size_t>(i)].is_number()) Fail(key, "expected numbers");
      out[i] = v[static_cast<std::size_t>(i)].get<double>();
    }
    return out;
  }
  Eigen::Matrix3d M3(const char* key) const {
    const Eigen::Matrix<double, 9, 1> v = V<9>(key);
    Eigen::Matrix3d m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m(r, c) = v[3 * r + c];
    return m;
  }
  In Sub(const char* key) const {
    const json& v = At(key);
    if (!v.is_object()) Fail(key, "expected an object");
    return In{v, channel};
  }
};

// The fusion filter's state: x (h, v, monocular bias, stereo bias, vergence bias) and P (5 x 5,
// symmetric, so its storage order does not matter), bias_scale_m; a session written before the
// stereo and vergence biases has 3 and 3 x 3 (h, v, monocular bias): those are read into the
// first components and the other two biases start absent.
void ReadFusionState(const In& f, HeightFusionState* out) {
  using St = HeightFusionState;
  const json& x = f.At("x");
  if (x.is_array() && x.size() == 3) {
    const Eigen::Vector3d x3 = f.V<3>("x");
    const Eigen::Matrix3d P3 = f.M3("P");
    out->x.setZero();
    out->x.head<3>() = x3;
    out->P.setZero();
    out->P.topLeftCorner<3, 3>() = P3;
    out->bias_scale_m.setZero();
    return;
  }
  out->x = f.V<St::kN>("x");
  const Eigen::Matrix<double, St::kN * St::kN, 1> P = f.V<St::kN * St::kN>("P");
  out->P = Eigen::Map<const St::Matrix>(P.data());
  out->bias_scale_m = f.V<3>("bias_scale_m");
  if (!out->x.allFinite() || !out->P.allFinite() || !out->bias_scale_m.allFinite() || !(out->bias_scale_m.array() >= 0).all())
    f.Fail("x", "expected finite numbers and bias scales >= 0");
}

json Parse(const std::string& text, const char* channel) {
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) throw SessionError(std::string(channel) + ": the message is not a JSON object");
  return j;
}

json Vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}
json Mat3(const Eigen::Matrix3d& m) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(m(r, c));
  return a;
}
json Rect(const cv::Rect& r) { return json::array({r.x, r.y, r.width, r.height}); }
cv::Rect RectFrom(const In& in, const char* key) {
  const json& v = in.At(key);
  if (!v.is_array() || v.size() != 4) in.Fail(key, "expected [x, y, width, height]");
  cv::Rect r;
  int* f[4] = {&r.x, &r.y, &r.width, &r.height};
  for (std::size_t i = 0; i < 4; ++i) {
    if (!v[i].is_number_integer()) in.Fail(key, "expected integers");
    const std::int64_t x = v[i].get<std::int64_t>();
    if (x < -(1 << 20) || x > (1 << 20)) in.Fail(key, "out of range");
    *f[i] = static_cast<int>(x);
  }
  return r;
}

json Transform(const RigidTransform& X) { return json{{"R", Mat3(X.rotation())}, {"p", Vec(X.translation())}}; }
RigidTransform TransformFrom(const In& in, const char* key) {
  const In t = in.Sub(key);
  return RigidTransform(t.M3("R"), t.V<3>("p"));
}

json Heads(const HeadAngles& h) {
  return json::array({h.head1.pan_rad, h.head1.tilt_rad, h.head2.pan_rad, h.head2.tilt_rad});
}
HeadAngles HeadsFrom(const In& in, const char* key) {
  const Eigen::Vector4d v = in.V<4>(key);
  HeadAngles h;
  h.head1.pan_rad = v[0];
  h.head1.tilt_rad = v[1];
  h.head2.pan_rad = v[2];
  h.head2.tilt_rad = v[3];
  return h;
}

json Attitude(const AttitudeSample& a) {
  json j{{"valid", a.valid}, {"t_ns", a.t_ns}, {"R_WB", Mat3(a.R_WB)}, {"tilt_sigma_rad", a.tilt_sigma_rad},
         {"yaw_sigma_rad", a.yaw_sigma_rad}, {"has_vertical_accel", a.has_vertical_accel}, {"a_z_W_mps2", a.a_z_W_mps2}};
  if (a.has_rate) j["w_WB_B"] = Vec(a.w_WB_B);  // absent in sessions recorded before it existed
  return j;
}
AttitudeSample AttitudeFrom(const In& in) {
  AttitudeSample a;
  a.valid = in.B("valid");
  a.t_ns = in.I("t_ns");
  a.R_WB = in.M3("R_WB");
  a.tilt_sigma_rad = in.D("tilt_sigma_rad");
  a.yaw_sigma_rad = in.D("yaw_sigma_rad");
  a.has_vertical_accel = in.B("has_vertical_accel");
  a.a_z_W_mps2 = in.D("a_z_W_mps2");
  if (in.Has("w_WB_B")) {
    a.has_rate = true;
    a.w_WB_B = in.V<3>("w_WB_B");
  }
  return a;
}

json Disk(const DiskImage& d) {
  return json{{"valid", d.valid},          {"in_image", d.in_image},           {"center_px", Vec(d.center_px)},
              {"centroid_px", Vec(d.centroid_px)}, {"area_px2", d.area_px2}, {"radius_px", d.radius_px},
              {"depth_m", d.depth_m}};
}
DiskImage DiskFrom(const In& in) {
  DiskImage d;
  d.valid = in.B("valid");
  d.in_image = in.B("in_image");
  d.center_px = in.V<2>("center_px");
  d.centroid_px = in.V<2>("centroid_px");
  d.area_px2 = in.D("area_px2");
  d.radius_px = in.D("radius_px");
  d.depth_m = in.D("depth_m");
  return d;
}

bool SourceFromName(const std::string& s, HeightSource* out) {
  for (HeightSource h : {HeightSource::kStereo, HeightSource::kVergence, HeightSource::kMonocular, HeightSource::kFused})
    if (s == HeightSourceName(h)) {
      *out = h;
      return true;
    }
  return false;
}
bool TrackStateFromName(const std::string& s, TrackState* out) {
  for (TrackState t : {TrackState::kSearching, TrackState::kTracking, TrackState::kLost})
    if (s == TrackStateName(t)) {
      *out = t;
      return true;
    }
  return false;
}

json Tracker(const TrackerState& t) {
  return json{{"state", TrackStateName(t.state)}, {"misses", t.misses},           {"has_track", t.has_track},
              {"last_centroid_px", Vec(t.last_centroid_px)}, {"velocity_px_s", Vec(t.velocity_px_s)},
              {"last_radius_px", t.last_radius_px}, {"last_t_ns", t.last_t_ns}};
}
TrackerState TrackerFrom(const In& in) {
  TrackerState t;
  if (!TrackStateFromName(in.S("state"), &t.state)) in.Fail("state", "expected searching, tracking or lost");
  t.misses = static_cast<int>(in.I("misses"));
  t.has_track = in.B("has_track");
  t.last_centroid_px = in.V<2>("last_centroid_px");
  t.velocity_px_s = in.V<2>("velocity_px_s");
  t.last_radius_px = in.D("last_radius_px");
  t.last_t_ns = in.I("last_t_ns");
  return t;
}

json Track(const RecordedTrack& t) {
  return json{{"found", t.found},           {"state", TrackStateName(t.state)}, {"centroid_px", Vec(t.centroid_px)},
              {"sigma_px", Vec(t.sigma_px)}, {"radius_px", t.radius_px},        {"area_px2", t.area_px2},
              {"roi", Rect(t.roi)},          {"used_full_frame", t.used_full_frame}};
}
RecordedTrack TrackFrom(const In& in) {
  RecordedTrack t;
  t.found = in.B("found");
  if (!TrackStateFromName(in.S("state"), &t.state)) in.Fail("state", "expected searching, tracking or lost");
  t.centroid_px = in.V<2>("centroid_px");
  t.sigma_px = in.V<2>("sigma_px");
  t.radius_px = in.D("radius_px");
  t.area_px2 = in.D("area_px2");
  t.roi = RectFrom(in, "roi");
  t.used_full_frame = in.B("used_full_frame");
  return t;
}
RecordedTrack TrackOf(const CameraTrack& c) {
  RecordedTrack t;
  t.found = c.result.found;
  t.state = c.result.state;
  t.roi = c.result.roi;
  t.used_full_frame = c.result.used_full_frame;
  if (c.result.found) {
    t.centroid_px = c.result.landmark.centroid_px;
    t.sigma_px = c.result.landmark.sigma_px;
    t.radius_px = c.result.landmark.radius_px;
    t.area_px2 = c.result.landmark.area_px2;
  }
  return t;
}


}  // namespace

const std::vector<ChannelSpec>& SessionChannels() {
  static const std::vector<ChannelSpec> channels = {
      {channel::kFrames, "qs.FramePair", "qsframe",
       "\"QSFP\", u32 little-endian header length n, n bytes of JSON header {index, t_ns, t_left_ns, t_right_ns, rig, "
       "measured [pan1, tilt1, pan2, tilt2] rad or null, attitude {...}, codec, width, height, left_bytes, "
       "right_bytes, dropped, left_jpeg_quality, right_jpeg_quality}, left_bytes of the left image, right_bytes of the right image (codec: "
       "core/record/frame_codec.h)"},
      {channel::kEstimates, "qs.Estimates", "json",
       "{index, t_ns, estimates: [{source, valid, h_m, sigma_m, reason, t_ns}], fusion_warning, p_SL, "
       "p_WS_estimated, warnings, latency_ms}"},
      {channel::kTracks, "qs.Tracks", "json",
       "{index, t_ns, left|right: {found, state, centroid_px, sigma_px, radius_px, area_px2, roi [x,y,w,h], "
       "used_full_frame}}"},
      {channel::kState, "qs.PipelineState", "json",
       "{index, t_ns, frames, stereo|vergence: {left|right: tracker state}, fusion: {...}}"},
      {channel::kTruth, "qs.Truth", "json",
       "{index, t_ns, X_WB, X_WS, X_WCl, X_WCr: {R: 9 row-major, p: 3}, heads, landmark_left, landmark_right, "
       "disparity_px, height_m, depth_m}"},
      {channel::kVehicle, "qs.Vehicle", "json",
       "{index, t_ns, p_WB, v_WB_W, q_WB [w,x,y,z], w_WB_B, rotor_speed_radps, command_h_m, command_offset_W, "
       "flown_source, flown_valid, flown_h_m, flown_sigma_m}"},
      {channel::kConfig, "qs.Config", "yaml", "the effective config (docs/config.md), complete"},
      {channel::kEvents, "qs.Event", "json", "{t_ns, kind, detail}"},
  };
  return channels;
}

std::string EstimatesToJson(const RecordedEstimates& e) {
  json est = json::array();
  for (const HeightEstimate& h : e.estimates)
    est.push_back({{"source", HeightSourceName(h.source)}, {"valid", h.valid}, {"h_m", h.h_m},
                   {"sigma_m", h.sigma_m}, {"reason", h.reason}, {"t_ns", h.t_ns}});
  json j{{"index", e.index},
         {"t_ns", e.t_ns},
         {"estimates", est},
         {"fusion_warning", e.fusion_warning},
         {"p_SL", e.p_SL ? Vec(*e.p_SL) : json()},
         {"p_WS_estimated", e.p_WS_estimated ? Vec(*e.p_WS_estimated) : json()},
         {"warnings", e.warnings},
         {"latency_ms", e.latency_ms}};
  return j.dump();
}

RecordedEstimates EstimatesFromJson(const std::string& text) {
  const json j = Parse(text, channel::kEstimates);
  const In in{j, channel::kEstimates};
  RecordedEstimates e;
  e.index = in.I("index");
  e.t_ns = in.I("t_ns");
  const json& est = in.At("estimates");
  if (!est.is_array()) in.Fail("estimates", "expected an array");
  for (const json& x : est) {
    if (!x.is_object()) in.Fail("estimates", "expected objects");
    const In ei{x, channel::kEstimates};
    HeightEstimate h;
    if (!SourceFromName(ei.S("source"), &h.source)) ei.Fail("source", "expected stereo, vergence, monocular or fused");
    h.valid = ei.B("valid");
    h.h_m = ei.D("h_m");
    h.sigma_m = ei.D("sigma_m");
    h.reason = ei.S("reason");
    h.t_ns = ei.I("t_ns");
    if (h.valid && !(std::isfinite(h.h_m) && std::isfinite(h.sigma_m))) ei.Fail("h_m", "a valid estimate must be finite");
    e.estimates.push_back(h);
  }
  e.fusion_warning = in.S("fusion_warning");
  if (in.Has("p_SL")) e.p_SL = in.V<3>("p_SL");
  if (in.Has("p_WS_estimated")) e.p_WS_estimated = in.V<3>("p_WS_estimated");
  const json& w = in.At("warnings");
  if (!w.is_array()) in.Fail("warnings", "expected an array");
  for (const json& x : w) {
    if (!x.is_string()) in.Fail("warnings", "expected strings");
    e.warnings.push_back(x.get<std::string>());
  }
  e.latency_ms = in.D("latency_ms");
  return e;
}

RecordedEstimates RecordedEstimatesOf(std::int64_t index, const PipelineSnapshot& snap) {
  RecordedEstimates e;
  e.index = index;
  e.t_ns = snap.t_ns;
  e.estimates = snap.estimates;
  e.fusion_warning = snap.fusion_warning;
  e.p_SL = snap.p_SL;
  e.p_WS_estimated = snap.p_WS_estimated;
  e.warnings = snap.warnings;
  e.latency_ms = snap.total_latency_ms();
  return e;
}

std::string TracksToJson(const RecordedTracks& t) {
  return json{{"index", t.index}, {"t_ns", t.t_ns}, {"left", Track(t.left)}, {"right", Track(t.right)}}.dump();
}
RecordedTracks TracksFromJson(const std::string& text) {
  const json j = Parse(text, channel::kTracks);
  const In in{j, channel::kTracks};
  RecordedTracks t;
  t.index = in.I("index");
  t.t_ns = in.I("t_ns");
  t.left = TrackFrom(in.Sub("left"));
  t.right = TrackFrom(in.Sub("right"));
  return t;
}
RecordedTracks RecordedTracksOf(std::int64_t index, const PipelineSnapshot& snap) {
  RecordedTracks t;
  t.index = index;
  t.t_ns = snap.t_ns;
  t.left = TrackOf(snap.track_left);
  t.right = TrackOf(snap.track_right);
  return t;
}

std::string PipelineStateToJson(std::int64_t index, std::int64_t t_ns, const PipelineState& s) {
  const HeightFusionState& f = s.fusion;
  json fusion{{"initialized", f.initialized},
              {"t_ns", f.t_ns},
              {"x", Vec(f.x)},
              {"P", Vec(Eigen::Map<const Eigen::VectorXd>(f.P.data(), f.P.size()))},
              {"bias_scale_m", Vec(f.bias_scale_m)},
              {"bias_initialized", f.bias_initialized},
              {"monocular_sigma_m", f.monocular_sigma_m},
              {"last_update_ns", f.last_update_ns},
              {"rejected_steps", f.rejected_steps}};
  json j{{"index", index},
         {"t_ns", t_ns},
         {"frames", s.frames},
         {"stereo", {{"left", Tracker(s.stereo.left)}, {"right", Tracker(s.stereo.right)}}},
         {"vergence", {{"left", Tracker(s.vergence.left)}, {"right", Tracker(s.vergence.right)}}},
         {"fusion", fusion}};
  return j.dump();
}

PipelineState PipelineStateFromJson(const std::string& text, std::int64_t* index) {
  const json j = Parse(text, channel::kState);
  const In in{j, channel::kState};
  PipelineState s;
  if (index) *index = in.I("index");
  s.frames = in.I("frames");
  const In st = in.Sub("stereo"), vg = in.Sub("vergence");
  s.stereo.left = TrackerFrom(st.Sub("left"));
  s.stereo.right = TrackerFrom(st.Sub("right"));
  s.vergence.left = TrackerFrom(vg.Sub("left"));
  s.vergence.right = TrackerFrom(vg.Sub("right"));
  const In f = in.Sub("fusion");
  s.fusion.initialized = f.B("initialized");
  s.fusion.t_ns = f.I("t_ns");
  ReadFusionState(f, &s.fusion);
  s.fusion.bias_initialized = f.B("bias_initialized");
  s.fusion.monocular_sigma_m = f.D("monocular_sigma_m");
  s.fusion.last_update_ns = f.I("last_update_ns");
  s.fusion.rejected_steps = static_cast<int>(f.I("rejected_steps"));
  return s;
}

std::string TruthToJson(std::int64_t index, std::int64_t t_ns, const FramePairTruth& t) {
  json j{{"index", index},
         {"t_ns", t_ns},
         {"X_WB", Transform(t.X_WB)},
         {"X_WS", Transform(t.X_WS)},
         {"X_WCl", Transform(t.X_WCl)},
         {"X_WCr", Transform(t.X_WCr)},
         {"heads", t.heads ? Heads(*t.heads) : json()},
         {"landmark_left", Disk(t.landmark_left)},
         {"landmark_right", Disk(t.landmark_right)},
         {"disparity_px", t.disparity_px},
         {"height_m", t.height_m},
         {"depth_m", t.depth_m}};
  return j.dump();
}
FramePairTruth TruthFromJson(const std::string& text) {
  const json j = Parse(text, channel::kTruth);
  const In in{j, channel::kTruth};
  FramePairTruth t;
  t.X_WB = TransformFrom(in, "X_WB");
  t.X_WS = TransformFrom(in, "X_WS");
  t.X_WCl = TransformFrom(in, "X_WCl");
  t.X_WCr = TransformFrom(in, "X_WCr");
  if (in.Has("heads")) t.heads = HeadsFrom(in, "heads");
  t.landmark_left = DiskFrom(in.Sub("landmark_left"));
  t.landmark_right = DiskFrom(in.Sub("landmark_right"));
  t.disparity_px = in.D("disparity_px");
  t.height_m = in.D("height_m");
  t.depth_m = in.D("depth_m");
  return t;
}

std::string VehicleToJson(std::int64_t index, std::int64_t t_ns, const VehicleSample& v) {
  json j{{"index", index},
         {"t_ns", t_ns},
         {"p_WB", Vec(v.p_WB)},
         {"v_WB_W", Vec(v.v_WB_W)},
         {"q_WB", json::array({v.q_WB.w(), v.q_WB.x(), v.q_WB.y(), v.q_WB.z()})},
         {"w_WB_B", Vec(v.w_WB_B)},
         {"rotor_speed_radps", v.rotor_speed_radps},
         {"command_h_m", v.command_h_m},
         {"command_offset_W", Vec(v.command_offset_W)},
         {"flown_source", v.flown_source},
         {"flown_valid", v.flown_valid},
         {"flown_h_m", v.flown_h_m},
         {"flown_sigma_m", v.flown_sigma_m}};
  return j.dump();
}
VehicleSample VehicleFromJson(const std::string& text) {
  const json j = Parse(text, channel::kVehicle);
  const In in{j, channel::kVehicle};
  VehicleSample v;
  v.p_WB = in.V<3>("p_WB");
  v.v_WB_W = in.V<3>("v_WB_W");
  const Eigen::Vector4d q = in.V<4>("q_WB");
  v.q_WB = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  v.w_WB_B = in.V<3>("w_WB_B");
  const json& r = in.At("rotor_speed_radps");
  if (!r.is_array() || r.size() > 64) in.Fail("rotor_speed_radps", "expected an array of at most 64 numbers");
  for (const json& x : r) {
    if (!x.is_number()) in.Fail("rotor_speed_radps", "expected numbers");
    v.rotor_speed_radps.push_back(x.get<double>());
  }
  v.command_h_m = in.D("command_h_m");
  v.command_offset_W = in.V<2>("command_offset_W");
  v.flown_source = in.S("flown_source");
  v.flown_valid = in.B("flown_valid");
  v.flown_h_m = in.D("flown_h_m");
  v.flown_sigma_m = in.D("flown_sigma_m");
  return v;
}

std::string EventToJson(const RecordedEvent& e) {
  return json{{"t_ns", e.t_ns}, {"kind", e.kind}, {"detail", e.detail}}.dump();
}
RecordedEvent EventFromJson(const std::string& text) {
  const json j = Parse(text, channel::kEvents);
  const In in{j, channel::kEvents};
  RecordedEvent e;
  e.t_ns = in.I("t_ns");
  e.kind = in.S("kind");
  e.detail = in.S("detail");
  return e;
}

std::vector<std::uint8_t> PackFrameMessage(const FrameMessageHeader& h, const std::vector<std::uint8_t>& left,
                                           const std::vector<std::uint8_t>& right) {
  json j{{"index", h.index},
         {"t_ns", h.t_ns},
         {"t_left_ns", h.t_left_ns},
         {"t_right_ns", h.t_right_ns},
         {"rig", RigName(h.rig)},
         {"measured", h.measured ? Heads(*h.measured) : json()},
         {"attitude", Attitude(h.attitude)},
         {"codec", h.codec},
         {"width", h.width},
         {"height", h.height},
         {"left_bytes", left.size()},
         {"right_bytes", right.size()},
         {"dropped", h.dropped},
         {"left_jpeg_quality", h.left_jpeg_quality},
         {"right_jpeg_quality", h.right_jpeg_quality}};
  const std::string text = j.dump();
  std::vector<std::uint8_t> out(8 + text.size() + left.size() + right.size());
  std::uint8_t* p = out.data();
  std::memcpy(p, "QSFP", 4);
  const std::uint32_t n = static_cast<std::uint32_t>(text.size());
  for (int i = 0; i < 4; ++i) p[4 + i] = static_cast<std::uint8_t>(n >> (8 * i));
  p += 8;
  if (!text.empty()) std::memcpy(p, text.data(), text.size());
  p += text.size();
  if (!left.empty()) std::memcpy(p, left.data(), left.size());
  p += left.size();
  if (!right.empty()) std::memcpy(p, right.data(), right.size());
  return out;
}

FrameMessageView UnpackFrameMessage(const std::uint8_t* data, std::size_t size) {
  const char* ch = channel::kFrames;
  if (size < 8 || std::memcmp(data, "QSFP", 4) != 0) throw SessionError(std::string(ch) + ": not a frame message (no QSFP magic)");
  const std::uint32_t n = static_cast<std::uint32_t>(data[4]) | static_cast<std::uint32_t>(data[5]) << 8 |
                          static_cast<std::uint32_t>(data[6]) << 16 | static_cast<std::uint32_t>(data[7]) << 24;
  if (n > size - 8) throw SessionError(std::string(ch) + ": header length " + std::to_string(n) + " beyond the message");
  const json j = Parse(std::string(reinterpret_cast<const char*>(data + 8), n), ch);
  const In in{j, ch};
  FrameMessageView v;
  FrameMessageHeader& h = v.header;
  h.index = in.I("index");
  h.t_ns = in.I("t_ns");
  h.t_left_ns = in.I("t_left_ns");
  h.t_right_ns = in.I("t_right_ns");
  if (!ParseRigName(in.S("rig"), &h.rig)) in.Fail("rig", "expected stereo or vergence");
  if (in.Has("measured")) h.measured = HeadsFrom(in, "measured");
  h.attitude = AttitudeFrom(in.Sub("attitude"));
  h.codec = in.S("codec");
  const std::int64_t w = in.I("width"), hh = in.I("height"), lb = in.I("left_bytes"), rb = in.I("right_bytes");
  if (w < 0 || w > 16384 || hh < 0 || hh > 16384) in.Fail("width", "image size out of range");
  if (lb < 0 || rb < 0) in.Fail("left_bytes", "negative");
  const std::size_t rest = size - 8 - n;
  if (static_cast<std::uint64_t>(lb) + static_cast<std::uint64_t>(rb) != rest)
    in.Fail("left_bytes", "the image sizes (" + std::to_string(lb) + " + " + std::to_string(rb) +
                              " bytes) do not match the message (" + std::to_string(rest) + " bytes)");
  h.width = static_cast<int>(w);
  h.height = static_cast<int>(hh);
  h.left_bytes = static_cast<std::size_t>(lb);
  h.right_bytes = static_cast<std::size_t>(rb);
  h.dropped = in.B("dropped");
  for (const auto& [key, q] : {std::pair{"left_jpeg_quality", &h.left_jpeg_quality},
                               std::pair{"right_jpeg_quality", &h.right_jpeg_quality}}) {
    if (!in.Has(key)) continue;  // written since issue 18
    const std::int64_t value = in.I(key);
    if (value < 0 || value > 100) in.Fail(key, "expected 0..100");
    *q = static_cast<int>(value);
  }
  v.left = data + 8 + n;
  v.right = v.left + h.left_bytes;
  return v;
}

std::uint32_t MessageCrc(const void* data, std::size_t size) {
  uLong crc = crc32(0L, Z_NULL, 0);
  const auto* p = static_cast<const Bytef*>(data);
  while (size > 0) {
    const uInt n = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    crc = crc32(crc, p, n);
    p += n;
    size -= n;
  }
  return static_cast<std::uint32_t>(crc);
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace qs
