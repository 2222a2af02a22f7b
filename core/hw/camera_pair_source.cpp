#include "core/hw/camera_pair_source.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/geometry/rotation.h"
#include "core/hw/camera_calibration.h"
#include "core/io/jpeg_quality.h"

namespace qs {
namespace {

std::int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string SizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

std::string Fmt(const char* format, double v) {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

}  // namespace

AttitudeSample FixedAttitude(const Eigen::Vector3d& rpy_deg) {
  const double k = M_PI / 180.0;
  EulerZyx e;
  e.roll = rpy_deg.x() * k;
  e.pitch = rpy_deg.y() * k;
  e.yaw = rpy_deg.z() * k;
  AttitudeSample a;
  a.R_WB = RotationFromEulerZyx(e);
  a.valid = true;
  return a;
}

CameraPairSource::CameraPairSource(std::unique_ptr<Camera> left, std::unique_ptr<Camera> right,
                                   CameraPairOptions options)
    : options_(std::move(options)), matcher_(0) {
  if (!left || !right) throw std::invalid_argument(options_.name + ": two cameras expected");
  if (!(options_.timeout_s > 0) || !(options_.retry_s > 0) || !(options_.default_fps > 0) ||
      !(options_.max_skew_ms >= 0) || !std::isfinite(options_.max_skew_ms))
    throw std::invalid_argument(
        options_.name + ": timeout_s, retry_s and default_fps must be > 0, max_skew_ms >= 0");
  left_.name = left->name();
  right_.name = right->name();
  for (Camera* c : {left.get(), right.get()}) {
    const std::string error = c->Open();
    if (!error.empty()) throw std::runtime_error(error);
  }
  const double fps = left->fps() > 0 ? left->fps() : right->fps();
  fps_ = fps > 0 ? fps : options_.default_fps;
  const double skew_ms = options_.max_skew_ms > 0 ? options_.max_skew_ms : 500.0 / fps_;
  matcher_ = PairMatcher(static_cast<std::int64_t>(std::llround(skew_ms * 1e6)));
  if (options_.calibration) {
    const cv::Size ls = left->size(), rs = right->size();
    if (ls.width > 0 && rs.width > 0 && ls != rs)
      throw std::invalid_argument(options_.name + ": the cameras deliver different sizes (left " +
                                  SizeText(ls) + ", right " + SizeText(rs) + ")");
    const cv::Size& want = options_.expected_size;
    const StereoCalibration& c = *options_.calibration;
    if (ls.width > 0) {
      PrepareRectifier(ls);
    } else if (want.width > 0) {
      PrepareRectifier(want);
    } else if (c.has_image_size()) {
      PrepareRectifier(cv::Size(c.left.width_px, c.left.height_px));
    }
  } else {
    calibration_note_ = "none: the images pass as they are (not rectified)";
  }
  if (options_.live) {
    left_.reader =
        std::make_unique<CameraReader>(std::move(left), "left", &signal_, true, options_.retry_s);
    right_.reader =
        std::make_unique<CameraReader>(std::move(right), "right", &signal_, true, options_.retry_s);
    left_.reader->Start();
    right_.reader->Start();
  } else {
    left_.camera = std::move(left);
    right_.camera = std::move(right);
  }
}

CameraPairSource::~CameraPairSource() {
  if (left_.reader) left_.reader->Stop();
  if (right_.reader) right_.reader->Stop();
}

void CameraPairSource::PrepareRectifier(cv::Size size) {
  PreparedRectification r =
      PrepareRectification(*options_.calibration, size, options_.name, options_.calibration_label);
  rectifier_ = std::move(r.rectifier);
  StereoRig rig = options_.mount_rig;
  rig.camera = r.rig.camera;
  rig.baseline_m = r.rig.baseline_m;
  rectified_rig_ = rig;
  calibration_note_ = r.note;
  rectifier_ready_ = true;
}

double CameraPairSource::pacing_period_s() const {
  return options_.live ? 0.0 : pacing_s_;
}

void CameraPairSource::Add(Side* side, bool left, CameraFrame frame) {
  const std::int64_t id = side->next_id++;
  ++side->reads;
  const bool accepted = left ? matcher_.AddLeft(frame.t_ns, id) : matcher_.AddRight(frame.t_ns, id);
  side->last_t_ns = frame.t_ns;
  if (accepted) side->frames.emplace_back(id, std::move(frame));
  Trim();
}

void CameraPairSource::Trim() {
  // Free the frames the matcher has let go (unpaired, rejected, or over its queue while the
  // other camera is away): ids below its oldest waiting one.
  for (Side* s : {&left_, &right_}) {
    const std::optional<std::int64_t> oldest =
        s == &left_ ? matcher_.oldest_left_id() : matcher_.oldest_right_id();
    while (!s->frames.empty() && (!oldest || s->frames.front().first < *oldest))
      s->frames.pop_front();
  }
}

std::optional<FramePair> CameraPairSource::TakePair() {
  const std::optional<MatchedPair> m = matcher_.Pop();
  if (!m) {
    Trim();
    return std::nullopt;
  }
  auto take = [](Side* side, std::int64_t id) {
    while (!side->frames.empty() && side->frames.front().first < id) side->frames.pop_front();
    if (side->frames.empty() || side->frames.front().first != id)
      throw std::logic_error("CameraPairSource: the matcher returned a frame it was not given");
    CameraFrame f = std::move(side->frames.front().second);
    side->frames.pop_front();
    return f;
  };
  CameraFrame l = take(&left_, m->left_id), r = take(&right_, m->right_id);
  if (options_.calibration && !rectifier_ready_) {
    try {
      if (l.image.size() != r.image.size())
        throw std::invalid_argument(options_.name + ": the cameras deliver different sizes (left " +
                                    SizeText(l.image.size()) + ", right " +
                                    SizeText(r.image.size()) + ")");
      PrepareRectifier(l.image.size());
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(e.what());
    }
  }
  FramePair pair;
  pair.rig = RigKind::kStereo;
  pair.t_ns = m->t_left_ns;
  pair.t_left_ns = m->t_left_ns;
  pair.t_right_ns = m->t_right_ns;
  if (rectifier_) {
    if (l.image.size() != rectifier_->image_size() || r.image.size() != rectifier_->image_size())
      throw std::runtime_error(options_.name + ": " + options_.calibration_label + " is for " +
                               SizeText(rectifier_->image_size()) +
                               " images, the cameras deliver " + SizeText(l.image.size()) +
                               " and " + SizeText(r.image.size()));
    RectifiedPair rect = rectifier_->Rectify(l.image, r.image);
    pair.left = rect.left;
    pair.right = rect.right;
  } else {
    pair.left = l.image;
    pair.right = r.image;
    pair.left_jpeg = l.jpeg;
    pair.right_jpeg = r.jpeg;
  }
  // Rectified or not, the pixels went through the camera's MJPG: its quality from its bytes.
  pair.left_jpeg_quality = JpegQualityOrZero(l.jpeg.get());
  pair.right_jpeg_quality = JpegQualityOrZero(r.jpeg.get());
  if (options_.attitude_rpy_deg) {
    pair.attitude = FixedAttitude(*options_.attitude_rpy_deg);
    pair.attitude.t_ns = pair.t_ns;
  }
  last_handoff_ns_ = std::max(l.handoff_ns, r.handoff_ns);
  return pair;
}

std::optional<FramePair> CameraPairSource::Produce() {
  for (;;) {
    if (std::optional<FramePair> p = TakePair()) return p;
    if (finished_) return std::nullopt;
    if (left_.ended || right_.ended) {
      matcher_.Finish();
      finished_ = true;
      continue;
    }
    const bool read_left =
        !left_.last_t_ns || (right_.last_t_ns && *left_.last_t_ns <= *right_.last_t_ns);
    Side* side = read_left ? &left_ : &right_;
    CameraFrame frame;
    std::string error;
    const CameraRead r = side->camera->Read(&frame, &error);
    if (r == CameraRead::kEnd) {
      side->ended = true;
    } else if (r == CameraRead::kFailed) {
      throw std::runtime_error(error);
    } else {
      frame.handoff_ns = SteadyNs();
      Add(side, read_left, std::move(frame));
    }
  }
}

std::string CameraPairSource::WaitReason() const {
  std::string why;
  for (const Side* s : {&left_, &right_}) {
    if (s->reader && s->reader->lost()) {
      const DeviceStatus st = s->reader->status();
      why += (why.empty() ? "" : "; ") + st.name + " lost (" + st.last_error +
             "), retrying every " + Fmt("%g", options_.retry_s) + " s";
    }
  }
  if (!why.empty()) return why;
  return "no camera pair within " + Fmt("%g", options_.timeout_s) + " s (frames: left " +
         std::to_string(left_.reads) + ", right " + std::to_string(right_.reads) +
         "; pairs rejected for skew: " + std::to_string(matcher_.rejected()) + ")";
}

std::optional<FramePair> CameraPairSource::Next() {
  std::optional<FramePair> out;
  std::int64_t handoff_ns = 0;
  if (!options_.live) {
    if (!started_) {
      started_ = true;
      ahead_ = Produce();
      next_handoff_ns_ = last_handoff_ns_;
    }
    out = std::move(ahead_);
    handoff_ns = next_handoff_ns_;
    ahead_ = Produce();  // read ahead for the pacing; TakePair set last_handoff_ns_ for it
    next_handoff_ns_ = last_handoff_ns_;
    last_handoff_ns_ = handoff_ns;
    pacing_s_ = (out && ahead_)
                    ? std::max(0.0, static_cast<double>(ahead_->t_ns - out->t_ns) * 1e-9)
                    : 1.0 / fps_;
  } else {
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(options_.timeout_s));
    for (;;) {
      const std::int64_t seen = signal_.generation();
      for (Side* s : {&left_, &right_}) {
        s->ended = s->reader->ended();
        if (std::optional<CameraFrame> f = s->reader->Take()) Add(s, s == &left_, std::move(*f));
      }
      out = TakePair();
      if (out) break;
      if (left_.ended || right_.ended) {
        matcher_.Finish();
        finished_ = true;
        out = TakePair();
        break;
      }
      if (!signal_.WaitChange(seen, deadline)) throw FrameTimeout(WaitReason());
    }
  }
  if (!out) return std::nullopt;
  ++pairs_;
  last_skew_ms_ = std::abs(static_cast<double>(out->t_right_ns - out->t_left_ns)) * 1e-6;
  max_skew_seen_ms_ = std::max(max_skew_seen_ms_, last_skew_ms_);
  recent_t_ns_.push_back(SteadyNs());
  while (recent_t_ns_.size() > 30) recent_t_ns_.pop_front();
  return out;
}

void CameraPairSource::OnSnapshot(const PipelineSnapshot& snapshot) {
  if (rectified_rig_)
    rig_error_ = CheckPipelineRig(*rectified_rig_, snapshot.fx_px, snapshot.baseline_m);
}

std::vector<DeviceStatus> CameraPairSource::device_status() const {
  std::vector<DeviceStatus> out;
  bool connected = true;
  for (const Side* s : {&left_, &right_}) {
    DeviceStatus st;
    if (s->reader) {
      st = s->reader->status();
    } else {
      st.name = std::string(s == &left_ ? "left " : "right ") + s->name;
      st.kind = "camera";
      st.connected = !s->ended;
      st.frames = s->reads;
      st.details = s->camera->details();
      if (s->ended) st.details.emplace_back("state", "ended");
    }
    if (s == &left_)
      st.dropped += matcher_.out_of_order_left();
    else
      st.dropped += matcher_.out_of_order_right();
    connected = connected && st.connected;
    out.push_back(std::move(st));
  }
  DeviceStatus pair;
  pair.name = "pair";
  pair.kind = "pair";
  pair.connected = connected;
  pair.frames = pairs_;
  pair.dropped = matcher_.unpaired_left() + matcher_.unpaired_right();
  pair.rejected = matcher_.rejected();
  pair.skew_ms = last_skew_ms_;
  pair.max_skew_ms = max_skew_seen_ms_;
  pair.last_error = rig_error_;
  if (recent_t_ns_.size() >= 2) {
    const double span_s = static_cast<double>(recent_t_ns_.back() - recent_t_ns_.front()) * 1e-9;
    if (span_s > 0) pair.frames_per_s = static_cast<double>(recent_t_ns_.size() - 1) / span_s;
  }
  pair.details.emplace_back("max_skew_ms",
                            Fmt("%g", static_cast<double>(matcher_.max_skew_ns()) * 1e-6));
  pair.details.emplace_back("unpaired", "left " + std::to_string(matcher_.unpaired_left()) +
                                            ", right " + std::to_string(matcher_.unpaired_right()));
  pair.details.emplace_back("out of order", "left " + std::to_string(matcher_.out_of_order_left()) +
                                                ", right " +
                                                std::to_string(matcher_.out_of_order_right()));
  pair.details.emplace_back(
      "calibration", calibration_note_.empty() ? "applied at the first frame" : calibration_note_);
  if (rectified_rig_)
    pair.details.emplace_back("rectified", "fx " + Fmt("%.2f", rectified_rig_->camera.fx_px) +
                                               " px, baseline " +
                                               Fmt("%.4f", rectified_rig_->baseline_m) + " m");
  pair.details.emplace_back(
      "attitude", options_.attitude_rpy_deg
                      ? "fixed roll " + Fmt("%g", options_.attitude_rpy_deg->x()) + ", pitch " +
                            Fmt("%g", options_.attitude_rpy_deg->y()) + ", yaw " +
                            Fmt("%g", options_.attitude_rpy_deg->z()) + " deg"
                      : "none (the estimators assume level)");
  pair.details.emplace_back(
      "read", options_.live ? "live (newest frame of each camera)" : "in time order (files)");
  out.push_back(std::move(pair));
  return out;
}

std::string CameraPairSource::SetControl(const std::string& device, const std::string& control,
                                         double value) {
  if (!options_.live) return "a recorded video has no controls";
  for (Side* s : {&left_, &right_}) {
    if (device == s->reader->device_name() || device == (s == &left_ ? "left" : "right")) {
      if (control != "exposure" && control != "gain" && control != "auto_exposure")
        return "unknown control '" + control + "' (known: exposure, gain, auto_exposure)";
      s->reader->QueueControl(control, value);
      return "";
    }
  }
  return "unknown device '" + device + "' (known: " + left_.reader->device_name() + ", " +
         right_.reader->device_name() + ")";
}

}  // namespace qs
