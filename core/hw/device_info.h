// What `quadsight-cli devices` and the Devices panel list: the cameras and HID devices found on
// this machine. Filled by the transports outside core (hw/v4l2_devices.h: ListCameras;
// hw/hidapi_transport.h: ListHidDevices); core only holds the plain data.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace qs {

struct CameraMode {
  std::string fourcc;  // "MJPG", "YUYV", ...
  int width = 0, height = 0;
  std::vector<double> rates_hz;  // discrete frame rates offered at this size (may be empty)
};

struct CameraInfo {
  std::string path;      // /dev/video0
  std::string name;      // the card name the driver reports ("HD Pro Webcam C920")
  std::string driver;    // "uvcvideo"
  std::string bus;       // "usb-0000:00:14.0-1": two cameras on one bus share its bandwidth
  bool capture = false;  // a video capture node (a UVC camera also exposes a metadata node)
  bool mjpg = false;     // offers MJPG
  std::vector<CameraMode> modes;
  std::string error;     // why it could not be queried ("permission denied"), "" none
};

struct HidDeviceInfo {
  std::string path;  // /dev/hidraw3 (hidapi's path)
  std::uint16_t vendor_id = 0, product_id = 0;
  std::uint16_t usage_page = 0, usage = 0;
  int interface_number = -1;
  std::string serial, manufacturer, product;
  bool ours = false;          // answered the pan-tilt protocol's identify (docs/pantilt_hid.md)
  int protocol_version = 0;   // from identify; 0 unknown
  std::string error;          // "permission denied: ...", "" none
};

}  // namespace qs

namespace qs {

// One line for `quadsight-cli devices` and the Devices panel:
//   "/dev/video0  HD Pro Webcam C920 (uvcvideo, usb-0000:00:14.0-1)  MJPG 1920x1080@30,...; YUYV ..."
//   "/dev/hidraw3  16c0:0486 usage page 0xffab  serial 1234  pan-tilt protocol v1"
std::string DescribeCamera(const CameraInfo& camera);
std::string DescribeHid(const HidDeviceInfo& device);

}  // namespace qs
