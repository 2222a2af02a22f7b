// The camera-pair sources' entry in the SourceRegistry (core/pipeline/source_registry.h), issue
// 17. Arguments follow core/hw/spec_options.h; an unknown option is an error.
//
//   cameras:A,B[;calib=F][;size=640x480][;fps=30][;fourcc=MJPG][;max_skew_ms=X][;exposure=E]
//          [;gain=G][;auto_exposure=0|1][;raw_mjpg=0|1][;timeout_ms=1000][;attitude=R,P,Y]
//       two V4L2 webcams (A, B: an index or a /dev/video path), read live (CameraPairSource).
//   videos:L,R[;times=TL,TR][;calib=F][;max_skew_ms=X][;attitude=R,P,Y][;live=0|1]
//       two recorded videos paced by their frame times (times files: video_camera.h); finite.
//       live=1 plays them in real time through the live path (reader threads, newest frame).
//   video:SBS[;calib=F][;attitude=R,P,Y][;live=0|1]
//       one side-by-side video, left half the left camera.
//   images:DIR[;calib=F][;rate_hz=2][;attitude=R,P,Y]
//       still pairs in a loop (ImageFolderSource).
// calib: an OpenCV stereo file, or two ROS camera_info files "left.yaml,right.yaml", as
// `height --calib`. attitude: a fixed mount's roll, pitch, yaw in degrees; without it the pair
// has no attitude and the estimators assume level. max_skew_ms: default half the frame period.
// A camera pair is a stereo rig: a vergence spec is refused (that is "heads").
#pragma once

#include <optional>

#include "core/config/config.h"
#include "core/geometry/rigs.h"
#include "core/pipeline/source_registry.h"

namespace qs {

void RegisterHardwareSources(SourceRegistry* registry);

// The stereo rig a calibrated camera-pair spec gives without opening its devices: the config's
// rig (its mount) with the calibration's rectified camera and baseline, as `height --calib` does,
// and as the source's own FrameSource::stereo_rig() (which the station runner uses). For a caller
// that needs the geometry before (or without) a source. nullopt for a spec of another kind or
// without calib. The calibration's image size is needed: from the file, else the spec's size=
// (cameras), the first image or video frame (images, videos), else 640x480. Throws as the
// factories do for a bad spec or calibration.
std::optional<StereoRig> StereoRigForSource(const SourceSpec& spec, const Config& config);

}  // namespace qs
