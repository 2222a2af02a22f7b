#include "core/record/frame_codec.h"
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
namespace qs {
FrameEncoding FrameEncoding::Parse(const std::string& t) {
  FrameEncoding e;
  if (t == "lossless") return e;
  if (t == "none") { e.kind = Kind::kNone; return e; }
  if (t.rfind("jpeg", 0) == 0) { e.kind = Kind::kJpeg; if (t.size() > 5) e.jpeg_quality = std::stoi(t.substr(5)); return e; }
  throw std::invalid_argument("--frames: expected lossless, jpeg[:Q] or none");
}
std::string FrameEncoding::ToString() const { return kind == Kind::kLossless ? "lossless" : kind == Kind::kNone ? "none" : "jpeg:" + std::to_string(jpeg_quality); }
EncodedImage EncodeImage(const cv::Mat& bgr, const FrameEncoding& e) {
  EncodedImage out; out.width = bgr.cols; out.height = bgr.rows;
  if (e.kind == FrameEncoding::Kind::kNone) { out.codec = "none"; return out; }
  if (e.kind == FrameEncoding::Kind::kJpeg) { out.codec = "jpeg"; cv::imencode(".jpg", bgr, out.bytes, {cv::IMWRITE_JPEG_QUALITY, e.jpeg_quality}); return out; }
  out.codec = "raw-bgr8"; cv::Mat c = bgr.clone(); out.bytes.assign(c.data, c.data + c.total() * 3); return out;
}
EncodedImage StoreJpeg(const std::vector<std::uint8_t>& jpeg, int w, int h) { EncodedImage o; o.codec = "jpeg"; o.width = w; o.height = h; o.bytes = jpeg; return o; }
cv::Mat DecodeImage(const EncodedImage& im) {
  if (im.codec == "raw-bgr8") { if (im.bytes.size() != size_t(im.width) * im.height * 3) throw std::runtime_error("raw size"); cv::Mat m(im.height, im.width, CV_8UC3); std::copy(im.bytes.begin(), im.bytes.end(), m.data); return m; }
  if (im.codec == "jpeg") { cv::Mat m = cv::imdecode(im.bytes, cv::IMREAD_COLOR); if (m.empty()) throw std::runtime_error("jpeg"); return m; }
  throw std::runtime_error("codec");
}
}
