// DeviceChoices: what an operator picks for a live source (in the Devices panel, or with
// `quadsight --source cameras|heads --cameras A,B --calib F --hid PATH`), and ComposeSourceSpec,
// the one function that turns those choices into a SourceSpec in the grammar of
// core/hw/spec_options.h:
//
//   stereo pair, cameras   cameras:/dev/video0,/dev/video2;calib=F;fourcc=MJPG;fps=30;size=640x480
//   stereo pair, files     videos:L,R;calib=F     video:SBS;calib=F     images:DIR;calib=F
//   heads                  heads:;cameras=/dev/video0,/dev/video2;hid=/dev/hidraw3
//                          heads:;cameras=videos:L,R;hid=sim            heads:;hid=sim
// (options only, as SpecOptions::ToString writes them and `quadsight-cli record --source heads
// --hid H` composes them; size, rate and the calibration are the camera pair's and are not added
// to a heads spec)
//
// A stereo pair runs with RigKind::kStereo, the heads with RigKind::kVergence. Units: sizes in
// pixels, the frame rate in Hz, the skew limit in ms. Plain data and a pure function: no UI, no
// devices opened; any thread.
//
// Throws std::invalid_argument with one line naming the field and what was expected (an empty
// camera, a path holding ',' or ';' that the grammar cannot carry, a size or rate out of range).
#pragma once

#include <optional>
#include <string>

#include "core/pipeline/source_registry.h"

namespace qs::ui {

enum class LiveRig { kStereoPair, kHeads };
// Where a pair's images come from.
enum class PairInput { kCameras, kVideos, kSideBySide, kImages };

const char* PairInputName(PairInput input);  // "cameras", "video files", "side-by-side video", "image folder"

struct DeviceChoices {
  LiveRig rig = LiveRig::kStereoPair;
  PairInput input = PairInput::kCameras;
  std::string left, right;  // kCameras: a /dev/video path or an index; kVideos: two video files
  std::string path;         // kSideBySide: one video file; kImages: a folder of pairs
  std::string calib_path;   // stereo pair: calibration file ("" none: images pass unrectified)
  std::string hid = "sim";  // heads: "sim" (the simulated controller) or a hidraw path
  // Heads with input kCameras and an empty left and right: the simulated heads render their
  // own cameras ("heads:hid=sim").
  // Cameras only; 0 (or ""): not written, the source's default.
  int width_px = 640, height_px = 480;
  double fps = 30.0;            // Hz
  std::string fourcc = "MJPG";  // two raw YUYV streams rarely fit one USB bus
  double max_skew_ms = 0.0;             // the pairing limit; 0: the source's default
};

SourceSpec ComposeSourceSpec(const DeviceChoices& choices);

// The inverse, for the panel to show the source the app started with: the choices that compose
// `spec` (other options of the spec are not represented). nullopt for a kind that is no live
// source (sim, replay) or an argument the grammar rejects.
std::optional<DeviceChoices> ChoicesFromSpec(const SourceSpec& spec);

}  // namespace qs::ui
