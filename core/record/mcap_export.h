// A session as an MCAP file for Foxglove (mcap_writer.h, foxglove.h): the frames as
// foxglove.CompressedImage (JPEG or PNG as stored: JPEG sessions keep their bytes; lossless
// frames are written as PNG) on /camera/left and /camera/right, the true and estimated rig poses
// as foxglove.PoseInFrame on /pose/true and /pose/estimated, and the estimates, tracks, vehicle
// and events as JSON channels with their JSON schemas. Indexed, with a summary section, in
// chunks of at most 0.5 s so Foxglove can seek.
#pragma once

#include <cstdint>
#include <string>

#include "core/record/session_reader.h"

namespace qs {

struct McapExportStats {
  std::int64_t messages = 0;
  int channels = 0;
};

// Throws SessionError naming the file when it cannot be written.
McapExportStats ExportMcap(const SessionReader& session, const std::string& path);

}  // namespace qs
