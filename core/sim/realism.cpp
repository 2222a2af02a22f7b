#include "core/sim/realism.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include "core/sim/servo.h"

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

void Require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw std::invalid_argument("realism." + field + ": expected " + expected);
}

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

const std::vector<std::string>& RealismProfile::EffectNames() {
  static const std::vector<std::string> names{"calibration", "unsync",   "rolling_shutter",  "motion_blur",
                                              "defocus",     "mjpg",     "exposure_mismatch", "flicker"};
  return names;
}

RealismProfile RealismProfile::Ideal() { return RealismProfile{}; }

RealismProfile RealismProfile::Realistic() {
  RealismProfile p;
  p.calibration.on = p.unsync.on = p.rolling_shutter.on = p.motion_blur.on = true;
  p.defocus.on = p.mjpg.on = p.exposure_mismatch.on = p.flicker.on = true;
  return p;
}

namespace {
bool* Switch(RealismProfile* p, const std::string& effect) {
  if (effect == "calibration") return &p->calibration.on;
  if (effect == "unsync") return &p->unsync.on;
  if (effect == "rolling_shutter") return &p->rolling_shutter.on;
  if (effect == "motion_blur") return &p->motion_blur.on;
  if (effect == "defocus") return &p->defocus.on;
  if (effect == "mjpg") return &p->mjpg.on;
  if (effect == "exposure_mismatch") return &p->exposure_mismatch.on;
  if (effect == "flicker") return &p->flicker.on;
  std::string list;
  for (const std::string& n : RealismProfile::EffectNames()) list += (list.empty() ? "" : ", ") + n;
  throw std::invalid_argument("realism effect: expected one of " + list + ", got '" + effect + "'");
}
}  // namespace

RealismProfile RealismProfile::Only(const std::string& effect) {
  RealismProfile p;
  *Switch(&p, effect) = true;
  return p;
}

namespace {

std::string TrimBlanks(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::string JoinEffects(const std::vector<std::string>& names, const char* separator) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : separator) + n;
  return out;
}

}  // namespace

RealismProfile RealismProfile::Parse(const std::string& text) {
  const std::string expected =
      "expected ideal, realistic or a comma-separated list of effects (" + JoinEffects(EffectNames(), ", ") + ")";
  const std::string whole = TrimBlanks(text);
  if (whole == "ideal") return Ideal();
  if (whole == "realistic") return Realistic();
  if (whole.empty()) throw std::invalid_argument(expected + ", got an empty value");
  RealismProfile p;
  std::vector<std::string> seen;
  std::size_t begin = 0;
  while (true) {
    const auto comma = whole.find(',', begin);
    const std::string name = TrimBlanks(whole.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (name.empty()) throw std::invalid_argument(expected + ", got an empty name in '" + text + "'");
    bool known = false;
    for (const std::string& n : EffectNames()) known = known || n == name;
    if (!known) throw std::invalid_argument(expected + ", got '" + name + "'" + (name == whole ? "" : " in '" + text + "'"));
    for (const std::string& n : seen) {
      if (n == name) throw std::invalid_argument(expected + ", each once; got '" + name + "' twice in '" + text + "'");
    }
    seen.push_back(name);
    *Switch(&p, name) = true;
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return p;
}

std::vector<std::string> RealismProfile::OnEffects() const {
  std::vector<std::string> on;
  for (const std::string& n : EffectNames()) {
    if (IsOn(n)) on.push_back(n);
  }
  return on;
}

std::string RealismProfile::Name() const {
  const std::vector<std::string> on = OnEffects();
  if (on.empty()) return "ideal";
  if (on.size() == EffectNames().size()) return "realistic";
  return JoinEffects(on, ",");
}

std::string RealismProfile::Describe() const {
  const std::string name = Name();
  if (name == "ideal") return name;
  const std::string list = JoinEffects(OnEffects(), ", ");
  return name == "realistic" ? name + " (" + list + ")" : list;
}

void ApplyRealismCalibration(const RealismProfile& realism, const std::string& servo_profile, PipelineOptions* o) {
  if (!realism.calibration.on) return;
  o->stereo_uncertainty = realism.StereoUncertainty();
  o->heads_uncertainty = realism.HeadsUncertainty();
  EncoderSpec spec = ServoParams::Profile(servo_profile).encoder();
  spec.backlash_rad += realism.calibration.backlash_rad;
  o->encoder = spec;
}

void CheckConfigRealism(const Config& config, const std::string& source) {
  try {
    RealismProfile::Parse(config.simulation.realism);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source, 0, 0, "simulation.realism", e.what());
  }
}

RealismProfile RealismOfConfig(const Config& config) {
  try {
    return RealismProfile::Parse(config.simulation.realism);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("simulation.realism: ") + e.what());
  }
}

bool RealismProfile::IsOn(const std::string& effect) const {
  RealismProfile copy = *this;
  return *Switch(&copy, effect);
}

bool RealismProfile::AnyOn() const {
  for (const std::string& n : EffectNames()) {
    if (IsOn(n)) return true;
  }
  return false;
}

void RealismProfile::Validate() const {
  calibration.stereo.Validate("realism.calibration.stereo.");
  calibration.heads.Validate("realism.calibration.heads.");
  Require(Finite(calibration.backlash_rad) && calibration.backlash_rad >= 0 && calibration.backlash_rad <= 0.1,
          "calibration.backlash_rad", "a dead band in [0, 0.1] rad");
  Require(Finite(unsync.max_offset_frames) && unsync.max_offset_frames >= 0 && unsync.max_offset_frames <= 1,
          "unsync.max_offset_frames", "a fraction of the frame period in [0, 1]");
  Require(Finite(rolling_shutter.row_time_s) && rolling_shutter.row_time_s >= 0 && rolling_shutter.row_time_s <= 1e-3,
          "rolling_shutter.row_time_s", "a row time in [0, 1 ms]");
  Require(Finite(motion_blur.exposure_time_s) && motion_blur.exposure_time_s >= 0 && motion_blur.exposure_time_s <= 0.1,
          "motion_blur.exposure_time_s", "an exposure time in [0, 0.1] s");
  Require(Finite(defocus.sigma_px) && defocus.sigma_px >= 0 && defocus.sigma_px <= 20, "defocus.sigma_px",
          "a PSF sigma in [0, 20] px");
  Require(mjpg.quality >= 1 && mjpg.quality <= 100, "mjpg.quality", "a JPEG quality in [1, 100]");
  Require(Finite(exposure_mismatch.gain_rel) && exposure_mismatch.gain_rel >= 0 && exposure_mismatch.gain_rel < 0.9,
          "exposure_mismatch.gain_rel", "a relative gain in [0, 0.9)");
  Require(Finite(exposure_mismatch.channel_rel) && exposure_mismatch.channel_rel >= 0 &&
              exposure_mismatch.channel_rel < 0.9,
          "exposure_mismatch.channel_rel", "a relative gain in [0, 0.9)");
  Require(Finite(flicker.depth) && flicker.depth >= 0 && flicker.depth < 1, "flicker.depth",
          "a modulation depth in [0, 1)");
  Require(Finite(flicker.mains_hz) && flicker.mains_hz > 0 && flicker.mains_hz <= 1000, "flicker.mains_hz",
          "a mains frequency in (0, 1000] Hz");
}

StereoCalibrationUncertainty RealismProfile::StereoUncertainty() const {
  return calibration.on ? calibration.stereo : StereoCalibrationUncertainty{};
}

HeadsCalibrationUncertainty RealismProfile::HeadsUncertainty() const {
  return calibration.on ? calibration.heads : HeadsCalibrationUncertainty{};
}

RealismDraw DrawRealism(const RealismProfile& p, double frame_period_s, std::uint64_t seed) {
  p.Validate();
  // Every draw is taken whether or not its effect is on, so that turning one effect on does not
  // change another's draw (the budget compares runs that differ by one switch).
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  RealismDraw d;
  const StereoCalibrationUncertainty& s = p.calibration.stereo;
  const double focal = s.focal_rel * n01(rng), baseline = s.baseline_rel * n01(rng);
  const double cx = s.principal_px * n01(rng), cy = s.principal_px * n01(rng);
  const double rx = s.rotation_rad.x() * n01(rng), ry = s.rotation_rad.y() * n01(rng), rz = s.rotation_rad.z() * n01(rng);
  std::array<double, 4> offsets{};
  for (std::size_t j = 0; j < 4; ++j) offsets[j] = p.calibration.heads.encoder_offset_rad[j] * n01(rng);
  const double delay = u01(rng) * p.unsync.max_offset_frames * frame_period_s;
  const double gain = 1.0 + p.exposure_mismatch.gain_rel * (2 * u01(rng) - 1);
  cv::Vec3d channel;
  for (int c = 0; c < 3; ++c) channel[c] = 1.0 + p.exposure_mismatch.channel_rel * (2 * u01(rng) - 1);
  const double phase = 2 * kPi * u01(rng);
  if (p.calibration.on) {
    d.stereo.focal_rel = focal;
    d.stereo.baseline_rel = baseline;
    d.stereo.principal_px = Eigen::Vector2d(cx, cy);
    d.stereo.rotation_rad = Eigen::Vector3d(rx, ry, rz);
    d.encoder_offset_rad = offsets;
    d.backlash_rad = p.calibration.backlash_rad;
  }
  if (p.unsync.on) d.right_delay_s = delay;
  if (p.exposure_mismatch.on) {
    d.right_gain = gain;
    d.right_channel_gain_bgr = channel;
  }
  if (p.flicker.on) d.flicker_phase_rad = phase;
  return d;
}

double FlickerGain(const RealismProfile::Flicker& f, double phase_rad, double t_s, double exposure_s) {
  // Light 1 + depth cos(w t + phase), w = 2 pi (2 mains_hz): its mean over the exposure.
  const double w = 2 * kPi * 2 * f.mains_hz;
  if (exposure_s * w < 1e-6) return 1.0 + f.depth * std::cos(w * t_s + phase_rad);
  return 1.0 + f.depth * (std::sin(w * (t_s + exposure_s) + phase_rad) - std::sin(w * t_s + phase_rad)) / (w * exposure_s);
}

SensorModel RealisticSensor(const SensorModel& base, const RealismProfile& p, const RealismDraw& d, int camera,
                            double t_s) {
  SensorModel s = base;
  if (p.motion_blur.on) {
    s.motion_blur = true;
    s.exposure_time_s = p.motion_blur.exposure_time_s;
  }
  if (p.rolling_shutter.on) s.row_time_s = p.rolling_shutter.row_time_s;
  if (p.defocus.on) s.defocus_sigma_px = p.defocus.sigma_px;
  if (p.mjpg.on) s.jpeg_quality = p.mjpg.quality;
  if (p.exposure_mismatch.on && camera == 1) {
    s.exposure *= d.right_gain;
    s.channel_gain_bgr = d.right_channel_gain_bgr;
  }
  if (p.flicker.on) s.exposure *= FlickerGain(p.flicker, d.flicker_phase_rad, t_s, p.motion_blur.exposure_time_s);
  s.Validate();
  return s;
}

}  // namespace qs
