#include "hw/v4l2_devices.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

namespace qs {
namespace {

// A driver that never returns EINVAL must not make us loop forever.
constexpr std::uint32_t kMaxEntries = 512;

int Ioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

std::string ErrnoText(int err) { return std::error_code(err, std::generic_category()).message(); }

// V4L2's fixed-size text fields are NUL-terminated by the spec; do not rely on it.
template <std::size_t N>
std::string FieldText(const std::uint8_t (&field)[N]) {
  const auto* begin = reinterpret_cast<const char*>(field);
  return std::string(begin, strnlen(begin, N));
}

// Frames per second from a frame interval (s); 0 for a degenerate one. Rounded to 0.01 Hz:
// drivers give 30 Hz as 333333/10000000.
double RateHz(const v4l2_fract& interval) {
  if (interval.numerator == 0 || interval.denominator == 0) return 0.0;
  const double hz = static_cast<double>(interval.denominator) / static_cast<double>(interval.numerator);
  return std::round(hz * 100.0) / 100.0;
}

std::vector<double> FrameRates(int fd, std::uint32_t pixelformat, int width, int height) {
  std::vector<double> rates;
  for (std::uint32_t i = 0; i < kMaxEntries; ++i) {
    v4l2_frmivalenum e{};
    e.index = i;
    e.pixel_format = pixelformat;
    e.width = static_cast<std::uint32_t>(width);
    e.height = static_cast<std::uint32_t>(height);
    if (Ioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &e) != 0) break;
    if (e.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      const double hz = RateHz(e.discrete);
      if (hz > 0.0) rates.push_back(hz);
    } else {  // stepwise or continuous: the shortest interval is the highest rate
      const double hz = RateHz(e.stepwise.min);
      if (hz > 0.0) rates.push_back(hz);
      break;
    }
  }
  return rates;
}

void AddModes(int fd, const std::string& fourcc, std::uint32_t pixelformat, std::vector<CameraMode>* modes) {
  for (std::uint32_t i = 0; i < kMaxEntries; ++i) {
    v4l2_frmsizeenum e{};
    e.index = i;
    e.pixel_format = pixelformat;
    if (Ioctl(fd, VIDIOC_ENUM_FRAMESIZES, &e) != 0) break;
    CameraMode mode;
    mode.fourcc = fourcc;
    const bool discrete = e.type == V4L2_FRMSIZE_TYPE_DISCRETE;
    mode.width = static_cast<int>(discrete ? e.discrete.width : e.stepwise.max_width);
    mode.height = static_cast<int>(discrete ? e.discrete.height : e.stepwise.max_height);
    if (mode.width <= 0 || mode.height <= 0) continue;
    mode.rates_hz = FrameRates(fd, pixelformat, mode.width, mode.height);
    modes->push_back(std::move(mode));
    if (!discrete) break;  // a range: its largest size stands for it
  }
}

void QueryNode(int fd, CameraInfo* camera) {
  v4l2_capability cap{};
  if (Ioctl(fd, VIDIOC_QUERYCAP, &cap) != 0) {
    camera->error = "not a V4L2 device (VIDIOC_QUERYCAP: " + ErrnoText(errno) + ")";
    return;
  }
  camera->name = FieldText(cap.card);
  camera->driver = FieldText(cap.driver);
  camera->bus = FieldText(cap.bus_info);
  // capabilities covers every node of the physical device; device_caps this node.
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  camera->capture = (caps & V4L2_CAP_VIDEO_CAPTURE) != 0;
  if (!camera->capture) return;
  for (std::uint32_t i = 0; i < kMaxEntries; ++i) {
    v4l2_fmtdesc f{};
    f.index = i;
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (Ioctl(fd, VIDIOC_ENUM_FMT, &f) != 0) break;
    if (f.pixelformat == V4L2_PIX_FMT_MJPEG) camera->mjpg = true;
    AddModes(fd, FourccText(f.pixelformat), f.pixelformat, &camera->modes);
  }
}

}  // namespace

std::string FourccText(std::uint32_t pixelformat) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const auto c = static_cast<char>((pixelformat >> (8 * i)) & 0xFF);
    s += (c >= 0x20 && c <= 0x7E) ? c : '?';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::string CameraOpenErrorMessage(const std::string& path, int err) {
  if (err == EACCES || err == EPERM) {
    return "permission denied on " + path +
           ": add the user to group video (sudo usermod -aG video $USER), then log out and in";
  }
  return "cannot open " + path + ": " + ErrnoText(err);
}

int VideoNodeNumber(const std::string& name) {
  const std::string prefix = "video";
  if (name.size() <= prefix.size() || name.size() > prefix.size() + 6 || name.compare(0, prefix.size(), prefix) != 0)
    return -1;
  const std::string digits = name.substr(prefix.size());
  if (digits.size() > 1 && digits[0] == '0') return -1;
  int n = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return -1;
    n = n * 10 + (c - '0');
  }
  return n;
}

std::vector<CameraInfo> ListCameras(const std::string& dev_dir) {
  namespace fs = std::filesystem;
  std::vector<std::pair<int, std::string>> nodes;
  std::error_code ec;
  for (fs::directory_iterator it(dev_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const int number = VideoNodeNumber(name);
    if (number >= 0) nodes.emplace_back(number, it->path().string());
  }
  std::sort(nodes.begin(), nodes.end());

  std::vector<CameraInfo> cameras;
  for (const auto& [number, path] : nodes) {
    CameraInfo camera;
    camera.path = path;
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
      camera.error = CameraOpenErrorMessage(path, errno);  // a dangling link, a node gone meanwhile
    } else if (!S_ISCHR(st.st_mode)) {
      camera.error = "not a V4L2 device (not a character device)";  // nothing else gets opened
    } else {
      const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
      if (fd < 0) {
        camera.error = CameraOpenErrorMessage(path, errno);
      } else {
        QueryNode(fd, &camera);
        ::close(fd);
      }
    }
    cameras.push_back(std::move(camera));
  }
  return cameras;
}

}  // namespace qs
