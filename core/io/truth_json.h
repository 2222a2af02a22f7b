// JSON of a FramePair's metadata and ground truth (truth.json of `quadsight-cli render`, and the
// per-frame records of later commands). Units in the key names; poses as position, Z-Y-X angles
// and the 4x4 matrix (row-major), so that any tool can read them without our conventions.
#pragma once

#include <string>

#include "core/geometry/camera.h"
#include "core/frames/frame_pair.h"

namespace qs {

// Pretty-printed JSON (indent 2) with a trailing newline. `seed` and `intrinsics` are recorded
// alongside the pair so that the images can be regenerated and re-projected.
std::string FramePairToJson(const FramePair& pair, const CameraIntrinsics& intrinsics, std::uint64_t seed,
                            double landmark_radius_m);

}  // namespace qs
