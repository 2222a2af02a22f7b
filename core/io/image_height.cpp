#include "core/io/image_height.h"

#include <cmath>

#include "core/estimation/height_estimate.h"
#include "core/pipeline/pipeline.h"

namespace qs {
namespace {

std::string SizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// False (with the reason set) when the sizes do not fit the camera.
bool SizesFit(const cv::Mat& a, const cv::Mat& b, const CameraIntrinsics& camera, ImageHeightResult* out) {
  if (a.size() != b.size()) {
    out->reason = "the two images differ in size (" + SizeText(a.cols, a.rows) + " and " + SizeText(b.cols, b.rows) + ")";
    return false;
  }
  if (a.cols != camera.width_px || a.rows != camera.height_px) {
    out->reason = "the camera model is for " + SizeText(camera.width_px, camera.height_px) + " images, these are " +
                  SizeText(a.cols, a.rows);
    return false;
  }
  return true;
}

// One pair through a fresh pipeline; fills the result's landmarks.
PipelineSnapshot RunPipeline(const FramePair& pair, const HsvThresholds& hsv, double landmark_radius_m,
                             const PipelineOptions& options, ImageHeightResult* out) {
  Config config;
  config.hsv = hsv;
  config.landmark.radius_m = landmark_radius_m;
  Pipeline pipeline(config, options);
  PipelineState state;
  PipelineSnapshot s = pipeline.Step(pair, &state);
  const TrackResult& ta = s.track_left.result;
  const TrackResult& tb = s.track_right.result;
  if (ta.found) out->landmark_left = ImageLandmark{ta.landmark.centroid_px.x(), ta.landmark.centroid_px.y(), ta.landmark.radius_px};
  if (tb.found) out->landmark_right = ImageLandmark{tb.landmark.centroid_px.x(), tb.landmark.centroid_px.y(), tb.landmark.radius_px};
  return s;
}

FramePair PairOf(RigKind rig, const cv::Mat& a, const cv::Mat& b, const Eigen::Matrix3d& R_WB) {
  FramePair pair;
  pair.rig = rig;
  pair.left = a;
  pair.right = b;
  pair.attitude.R_WB = R_WB;
  pair.attitude.valid = true;  // the user's --attitude, level by default: given, not assumed
  return pair;
}

PipelineOptions ImageOptions() {
  PipelineOptions o;
  o.dense_disparity = false;
  o.poc_surface = false;
  return o;
}

void Finish(bool valid, double h, double sigma, const std::string& reason, ImageHeightResult* out) {
  const std::string implausible = valid ? ImplausibleHeightReason(h, sigma) : "";
  if (valid && implausible.empty()) {
    out->valid = true;
    out->h_m = h;
    out->sigma_m = sigma;
  } else {
    out->valid = false;
    out->reason = valid ? implausible : reason;
    out->disparity_px.reset();
  }
}

}  // namespace

ImageHeightResult StereoHeightFromImages(const cv::Mat& left_bgr, const cv::Mat& right_bgr, const StereoRig& rig,
                                         const StereoRectifier* rectifier, const HsvThresholds& hsv,
                                         const Eigen::Matrix3d& R_WB, const StereoHeightOptions& options) {
  ImageHeightResult out;
  out.system = "stereo";
  cv::Mat left = left_bgr, right = right_bgr;
  if (rectifier) {
    if (left.size() != right.size()) {
      out.reason = "the two images differ in size (" + SizeText(left.cols, left.rows) + " and " +
                   SizeText(right.cols, right.rows) + ")";
      return out;
    }
    if (left.size() != rectifier->image_size()) {
      out.reason = "the calibration is for " + SizeText(rectifier->image_size().width, rectifier->image_size().height) +
                   " images, these are " + SizeText(left.cols, left.rows);
      return out;
    }
    const RectifiedPair r = rectifier->Rectify(left, right);
    left = r.left;
    right = r.right;
  }
  if (!SizesFit(left, right, rig.camera, &out)) return out;
  PipelineOptions po = ImageOptions();
  po.stereo_rig = rig;
  po.stereo_subpixel = options.subpixel;
  po.stereo_uncertainty = options.calibration;
  const PipelineSnapshot snap = RunPipeline(PairOf(RigKind::kStereo, left, right, R_WB), hsv, options.landmark_radius_m, po, &out);
  const StereoMeasurement m = snap.stereo ? *snap.stereo : StereoMeasurement{};
  if (m.valid) out.disparity_px = m.disparity_px;
  Finish(m.valid, m.height_m, m.sigma_height_m, snap.stereo ? m.reason : "no stereo estimate", &out);
  return out;
}

ImageHeightResult VergenceHeightFromImages(const cv::Mat& head1_bgr, const cv::Mat& head2_bgr, const VergenceRig& rig,
                                           const HeadAngles& measured, const EncoderSpec& encoder,
                                           const HsvThresholds& hsv, const Eigen::Matrix3d& R_WB,
                                           const VergenceHeightOptions& options) {
  ImageHeightResult out;
  out.system = "vergence";
  if (!SizesFit(head1_bgr, head2_bgr, rig.camera, &out)) return out;
  PipelineOptions po = ImageOptions();
  po.vergence_rig = rig;
  po.encoder = encoder;
  po.vergence_method = options.method;
  FramePair pair = PairOf(RigKind::kVergence, head1_bgr, head2_bgr, R_WB);
  pair.measured = measured;
  const PipelineSnapshot snap = RunPipeline(pair, hsv, options.landmark_radius_m, po, &out);
  const VergenceMeasurement m = snap.vergence ? *snap.vergence : VergenceMeasurement{};
  Finish(m.valid, m.height_m, m.sigma_height_m, snap.vergence ? m.reason : "no vergence estimate", &out);
  return out;
}

}  // namespace qs
