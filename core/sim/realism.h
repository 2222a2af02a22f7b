// The realistic rig (issue 18): the errors a rig a user can build has and our renderer does not,
// each a named switch with its default magnitude and where that magnitude comes from (the same
// list, with the sources, is docs/error_budget.md). The simulator renders with the TRUE rig (the
// nominal one perturbed by a per-flight draw); the estimators keep the nominal rig and get the
// profile's uncertainty (PipelineOptions::stereo_uncertainty / heads_uncertainty), as they would
// get a calibration's.
//
// Effects (RealismProfile::EffectNames(), the order of the budget):
//   calibration        per flight: focal, baseline, principal point and the right camera's
//                      rotation of the stereo pair; the heads' encoder offsets; plus backlash
//   unsync             the right camera (and head 2) exposes a per-flight delay after the left
//   rolling_shutter    each image row exposes row_time_s after the one above it
//   motion_blur        the image moves during the exposure
//   defocus            a Gaussian point-spread function
//   mjpg               JPEG compression at a webcam's MJPG quality
//   exposure_mismatch  the right camera's (head 2's) gain and white balance differ, per flight
//   flicker            mains lighting at twice the mains frequency, integrated over the exposure
// Always on, in every profile (not switches): the simulated AHRS (config.simulation.imu
// "default", core/sim/ahrs.h) and the servo's lag and limits (core/sim/servo.h).
//
// Flying it: config.simulation.realism ("ideal", "realistic" or a comma-separated list of effect
// names; RealismProfile::Parse) selects the rig that `fly` and the ground station's sim source fly
// (core/sim/world.h); the config layer cannot see these names, so whoever loads a config for the
// simulated world calls CheckConfigRealism (as CheckConfigFaults, faults.h).
//
// Units: s, rad, px; relative magnitudes as fractions (0.10 = 10 %). Draw() is deterministic for
// a seed. Validate() throws std::invalid_argument("realism.<effect>.<field>: expected ...").
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config/config.h"
#include "core/estimation/calibration_uncertainty.h"
#include "core/pipeline/pipeline.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/renderer.h"

namespace qs {

struct RealismProfile {
  struct Calibration {
    bool on = false;
    // 1 sigma of what a stereo calibration leaves: measured by `calibrate`'s bootstrap of
    // OpenCV's stereoCalibrate over the 13 OpenCV chessboard pairs in shared data (50 rounds,
    // seed 1; docs/calibration_uncertainty.md): focal 0.128 %, baseline 0.121 %, the rectified
    // principal point 1.21 px (shared by both cameras: the draw shifts both alike), rotation
    // about x / z 0.082 / 0.014 deg, and about y the rectified residual, the disparity offset at
    // infinity over f (0.16 px at f = 536 px: 0.017 deg). Issue 18 quoted a bootstrap with about
    // twice these (0.26 %, 0.28 %, 0.21 / 0.11 / 0.015 deg), whose 0.11 deg about y is the raw
    // extrinsic rotation that the fit trades against the cameras' cx; `--budget` with those is
    // in docs/error_budget.md for comparison.
    StereoCalibrationUncertainty stereo{0.00128, 0.00121, 1.21,
                                        Eigen::Vector3d(0.082, 0.0171, 0.014) * 3.14159265358979323846 / 180.0};
    // Encoder zero offsets left after the vergence calibration, per joint: one step of the
    // 14-bit encoder (2 pi / 16384 = 0.38 mrad), an assumption: a calibration that reads a
    // quantised encoder at rest knows its zero to about a step.
    HeadsCalibrationUncertainty heads{{3.835e-4, 3.835e-4, 3.835e-4, 3.835e-4}};
    // Play between the encoder (on the servo's output shaft, "14bit") and the camera mount:
    // 0.02 deg, an assumption for a screwed aluminium bracket; the "ax12" gear train has 0.3 deg.
    double backlash_rad = 0.02 * 3.14159265358979323846 / 180.0;
  } calibration;
  struct Unsync {
    bool on = false;
    // Free-running webcams: the right camera's delay is uniform in [0, max_offset_frames)
    // frame periods per flight (a hardware trigger: 0, switch off).
    double max_offset_frames = 1.0;
  } unsync;
  struct RollingShutter {
    bool on = false;
    // 32 us per row: a VGA sensor whose fastest mode is 60 Hz (OmniVision OV7725, the PS3 Eye's)
    // reads 480 rows plus ~30 of blanking in 1/60 s (1/(60 x 510) = 32.7 us); at 30 Hz such
    // webcams keep the pixel clock and add vertical blanking, so a frame reads out in ~15 ms.
    double row_time_s = 32e-6;
  } rolling_shutter;
  struct MotionBlur {
    bool on = false;
    // 8 ms: an indoor webcam's auto-exposure under ~500 lux at the sensor's default gain (the
    // project's sensor.exposure_time_s default). Also the integration time of `flicker`.
    double exposure_time_s = 0.008;
  } motion_blur;
  struct Defocus {
    bool on = false;
    // Gaussian PSF of sigma 0.7 px: a fixed-focus webcam lens at f/2-2.8 focused near its
    // hyperfocal distance; an assumption (issue 18 asks for a measured width: none is measured
    // here; the slanted-edge MTF of such webcams gives 0.5-1 px).
    double sigma_px = 0.7;
  } defocus;
  struct Mjpg {
    bool on = false;
    int quality = 80;  // libjpeg quality; an assumption for a UVC webcam's MJPG stream (typically 75-85)
  } mjpg;
  struct ExposureMismatch {
    bool on = false;
    // Auto-exposure and white balance run in each webcam on its own: per flight the right
    // camera's gain is drawn uniform in [-gain_rel, +gain_rel] and each colour channel's in
    // [-channel_rel, +channel_rel] (10 % and 3 %: the brief's magnitudes, assumptions).
    double gain_rel = 0.10;
    double channel_rel = 0.03;
  } exposure_mismatch;
  struct Flicker {
    bool on = false;
    // Light modulated at 2 x mains_hz with depth `depth` (= "percent flicker"): 20 %, an
    // assumption inside the range of magnetic-ballast fluorescent tubes and cheap LED drivers
    // (roughly 10-40 %; the kind of data IEEE 1789-2015 surveys), 50 Hz mains. Integrated over an 8 ms exposure this is a per-frame gain of +-4.7 %, which beats
    // with the 30 Hz frame rate (a 10 Hz pattern).
    double depth = 0.20;
    double mains_hz = 50.0;
  } flicker;

  static RealismProfile Ideal();      // every switch off
  static RealismProfile Realistic();  // every switch on, default magnitudes
  // Only the named effect on; throws std::invalid_argument naming the effects for another name.
  static RealismProfile Only(const std::string& effect);
  static const std::vector<std::string>& EffectNames();
  // "ideal" (Ideal()), "realistic" (Realistic()) or a comma-separated list of effect names, each
  // once (blanks around a name are ignored): those effects alone, default magnitudes. Throws
  // std::invalid_argument("expected ideal, realistic or ..., got '...'") naming the allowed
  // names and the bad word.
  static RealismProfile Parse(const std::string& text);
  // What Parse reads back as these switches: "ideal", "realistic", or the effects on, in
  // EffectNames() order, comma-separated ("calibration,unsync").
  std::string Name() const;
  // For a display: Name(), and for "realistic" the effects it turns on in parentheses.
  std::string Describe() const;
  std::vector<std::string> OnEffects() const;  // the effects on, in EffectNames() order

  bool IsOn(const std::string& effect) const;  // throws like Only for an unknown name
  bool AnyOn() const;
  void Validate() const;

  // The uncertainty the estimators are given (zero when calibration is off).
  StereoCalibrationUncertainty StereoUncertainty() const;
  HeadsCalibrationUncertainty HeadsUncertainty() const;
};

// What a calibration of this rig tells the pipeline, set in `options`: the stereo and heads
// uncertainty (StereoUncertainty / HeadsUncertainty) and, with calibration on, the encoders of
// servo_profile with the mount's backlash added (a known mechanical spec, like the encoder's
// step). The sweep's profiles and the world's flights both take their pipeline options from here.
// With calibration off it leaves `options` as it was.
// (In place: a PipelineOptions copied by value trips GCC's -Wmaybe-uninitialized on its empty
// std::optional rigs under -O2 with the sanitizers.)
void ApplyRealismCalibration(const RealismProfile& realism, const std::string& servo_profile, PipelineOptions* options);

// The config layer cannot see the effect names: whoever loads a config for the simulated world
// (config check, every CLI command, the GUI) calls this after LoadConfig. Throws ConfigError
// naming source and simulation.realism when it does not parse.
void CheckConfigRealism(const Config& config, const std::string& source);

// The profile config.simulation.realism names; throws std::invalid_argument
// ("simulation.realism: expected ...") when it does not parse.
RealismProfile RealismOfConfig(const Config& config);

// One flight's draw of the errors that are fixed over a flight.
struct RealismDraw {
  StereoRigError stereo;                             // the true stereo cameras (pair_simulator.h)
  std::array<double, 4> encoder_offset_rad{};        // head 1 pan, tilt, head 2 pan, tilt
  double backlash_rad = 0.0;
  double right_delay_s = 0.0;                        // unsync: t_right - t_left
  double right_gain = 1.0;                           // exposure_mismatch
  cv::Vec3d right_channel_gain_bgr{1.0, 1.0, 1.0};
  double flicker_phase_rad = 0.0;
};

// Deterministic for (profile, frame period, seed); every field is neutral for an effect that is off.
RealismDraw DrawRealism(const RealismProfile& profile, double frame_period_s, std::uint64_t seed);

// The sensor of camera `camera` (0 left / head 1, 1 right / head 2) for an exposure starting at
// t_s, from the config's: the profile's blur, defocus, rolling shutter, MJPG, mismatch and flicker.
SensorModel RealisticSensor(const SensorModel& base, const RealismProfile& profile, const RealismDraw& draw, int camera,
                            double t_s);

// The flicker gain (mean relative illumination) over an exposure [t_s, t_s + exposure_s].
double FlickerGain(const RealismProfile::Flicker& flicker, double phase_rad, double t_s, double exposure_s);

}  // namespace qs
