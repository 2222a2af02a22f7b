// The cameras on this machine as V4L2 sees them (library quadsight_v4l2, outside core because it
// speaks raw V4L2 ioctls): what `quadsight-cli devices` and the Devices panel list (core only
// holds the plain CameraInfo, core/hw/device_info.h). Capture itself is the camera sources'
// business (OpenCV, core/hw); this only asks.
//
// Per node /dev/videoN (sorted by N): VIDIOC_QUERYCAP (card, driver, bus_info; device_caps where
// the driver sets V4L2_CAP_DEVICE_CAPS, else capabilities), and for a video capture node its
// formats (VIDIOC_ENUM_FMT), sizes (VIDIOC_ENUM_FRAMESIZES: every discrete size; the largest of a
// stepwise or continuous range) and frame rates (VIDIOC_ENUM_FRAMEINTERVALS: every discrete
// rate; the highest of a range). A UVC camera also shows a metadata node: capture = false.
// Nodes are opened O_RDWR | O_NONBLOCK and closed again; nothing is streamed or changed.
//
// Threads: any thread; no shared state. Errors: never throws for a device problem; a node that
// cannot be opened or queried has CameraInfo::error ("permission denied on /dev/video0: add the
// user to group video ...", "not a V4L2 device ..."). A missing dev_dir gives an empty list.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/hw/device_info.h"

namespace qs {

// dev_dir: where to look for video<N> entries (tests pass a temporary folder).
std::vector<CameraInfo> ListCameras(const std::string& dev_dir = "/dev");

// --- Pure helpers (tested without a camera) ---------------------------------------------------

// "MJPG", "YUYV"; trailing spaces dropped, an unprintable byte as '?'.
std::string FourccText(std::uint32_t pixelformat);

// The one line for a video node that could not be opened with errno err:
//   EACCES/EPERM  "permission denied on /dev/video0: add the user to group video (sudo usermod
//                  -aG video $USER), then log out and in"
//   else          "cannot open /dev/video0: <strerror>"
std::string CameraOpenErrorMessage(const std::string& path, int err);

// N of a directory entry named "video<N>" (digits only, no leading zero unless "video0"); -1 for
// any other name.
int VideoNodeNumber(const std::string& name);

}  // namespace qs
