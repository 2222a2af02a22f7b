#include "core/record/foxglove.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace qs {
namespace {

// The timestamp object all three schemas share (foxglove/schemas: "title": "time").
constexpr const char* kTimeSchema = R"({
      "type": "object",
      "title": "time",
      "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}
      })";

std::string TimeSchema(const char* description) {
  return std::string(kTimeSchema) + R"(,
      "description": ")" +
         description + "\"\n    }";
}

nlohmann::json Timestamp(std::uint64_t t_ns) {
  return {{"sec", t_ns / 1'000'000'000u}, {"nsec", t_ns % 1'000'000'000u}};
}

}  // namespace

McapSchema FoxgloveCompressedImageSchema() {
  return {"foxglove.CompressedImage", "jsonschema",
          std::string(R"({
  "title": "foxglove.CompressedImage",
  "description": "A compressed image",
  "type": "object",
  "properties": {
    "timestamp": )") +
              TimeSchema("Timestamp of image") +
              R"(,
    "frame_id": {
      "type": "string",
      "description": "Frame of reference for the image. The origin of the frame is the optical center of the camera. +x points to the right in the image, +y points down, and +z points into the plane of the image."
    },
    "data": {"type": "string", "contentEncoding": "base64", "description": "Compressed image data"},
    "format": {"type": "string", "description": "Image format: jpeg, png or webp"}
  }
}
)"};
}

McapSchema FoxgloveRawImageSchema() {
  return {"foxglove.RawImage", "jsonschema",
          std::string(R"({
  "title": "foxglove.RawImage",
  "description": "A raw image",
  "type": "object",
  "properties": {
    "timestamp": )") +
              TimeSchema("Timestamp of image") +
              R"(,
    "frame_id": {
      "type": "string",
      "description": "Frame of reference for the image. The origin of the frame is the optical center of the camera. +x points to the right in the image, +y points down, and +z points into the plane of the image."
    },
    "width": {"type": "integer", "minimum": 0, "description": "Image width"},
    "height": {"type": "integer", "minimum": 0, "description": "Image height"},
    "encoding": {"type": "string", "description": "Encoding of the raw image data, e.g. bgr8, rgb8, mono8, mono16, 8UC1, 32FC1"},
    "step": {"type": "integer", "minimum": 0, "description": "Byte length of a single row"},
    "data": {"type": "string", "contentEncoding": "base64", "description": "Raw image data"}
  }
}
)"};
}

McapSchema FoxglovePoseInFrameSchema() {
  return {"foxglove.PoseInFrame", "jsonschema",
          std::string(R"({
  "title": "foxglove.PoseInFrame",
  "description": "A timestamped pose for an object or reference frame in 3D space",
  "type": "object",
  "properties": {
    "timestamp": )") +
              TimeSchema("Timestamp of pose") +
              R"(,
    "frame_id": {"type": "string", "description": "Frame of reference for pose position and orientation"},
    "pose": {
      "title": "foxglove.Pose",
      "description": "Pose in 3D space",
      "type": "object",
      "properties": {
        "position": {
          "title": "foxglove.Vector3",
          "description": "Point denoting position in 3D space",
          "type": "object",
          "properties": {
            "x": {"type": "number", "description": "x coordinate length"},
            "y": {"type": "number", "description": "y coordinate length"},
            "z": {"type": "number", "description": "z coordinate length"}
          }
        },
        "orientation": {
          "title": "foxglove.Quaternion",
          "description": "Quaternion denoting orientation in 3D space",
          "type": "object",
          "properties": {
            "x": {"type": "number", "description": "x value"},
            "y": {"type": "number", "description": "y value"},
            "z": {"type": "number", "description": "z value"},
            "w": {"type": "number", "description": "w value"}
          }
        }
      }
    }
  }
}
)"};
}

std::string Base64Encode(const std::uint8_t* data, std::size_t size) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= size; i += 3) {
    const std::uint32_t v =
        (std::uint32_t{data[i]} << 16) | (std::uint32_t{data[i + 1]} << 8) | data[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = size - i;  // 0, 1 or 2 bytes left: 2 or 3 symbols and padding
  if (rest > 0) {
    std::uint32_t v = std::uint32_t{data[i]} << 16;
    if (rest == 2) v |= std::uint32_t{data[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string Base64Encode(const std::vector<std::uint8_t>& data) {
  return Base64Encode(data.data(), data.size());
}

std::string CompressedImageJson(std::uint64_t t_ns, const std::string& frame_id,
                                const std::vector<std::uint8_t>& data, const std::string& format) {
  if (format != "jpeg" && format != "png" && format != "webp") {
    throw std::invalid_argument("CompressedImageJson: format '" + format +
                                "' is not jpeg, png or webp");
  }
  const nlohmann::json message = {{"timestamp", Timestamp(t_ns)},
                                  {"frame_id", frame_id},
                                  {"data", Base64Encode(data)},
                                  {"format", format}};
  return message.dump();
}

std::string RawImageJson(std::uint64_t t_ns, const std::string& frame_id, std::uint32_t width_px,
                         std::uint32_t height_px, const std::string& encoding,
                         std::uint32_t step_bytes, const std::vector<std::uint8_t>& data) {
  if (step_bytes < width_px) {
    throw std::invalid_argument("RawImageJson: step " + std::to_string(step_bytes) +
                                " is less than width " + std::to_string(width_px));
  }
  if (data.size() != std::uint64_t{step_bytes} * height_px) {
    throw std::invalid_argument("RawImageJson: data has " + std::to_string(data.size()) +
                                " bytes, step * height is " +
                                std::to_string(std::uint64_t{step_bytes} * height_px));
  }
  if (encoding.empty()) throw std::invalid_argument("RawImageJson: empty encoding");
  const nlohmann::json message = {
      {"timestamp", Timestamp(t_ns)}, {"frame_id", frame_id}, {"width", width_px},
      {"height", height_px},          {"encoding", encoding}, {"step", step_bytes},
      {"data", Base64Encode(data)}};
  return message.dump();
}

std::string PoseInFrameJson(std::uint64_t t_ns, const std::string& frame_id,
                            const Eigen::Vector3d& p_FB, const Eigen::Quaterniond& q_FB) {
  if (!p_FB.allFinite())
    throw std::invalid_argument("PoseInFrameJson: position p_FB is not finite");
  // JSON has no NaN; and Foxglove would draw a non-unit quaternion as a scaled, sheared frame.
  if (!q_FB.coeffs().allFinite() || std::abs(q_FB.norm() - 1.0) > 1e-6) {
    throw std::invalid_argument("PoseInFrameJson: orientation q_FB is not a unit quaternion");
  }
  const nlohmann::json message = {
      {"timestamp", Timestamp(t_ns)},
      {"frame_id", frame_id},
      {"pose",
       {{"position", {{"x", p_FB.x()}, {"y", p_FB.y()}, {"z", p_FB.z()}}},
        {"orientation", {{"x", q_FB.x()}, {"y", q_FB.y()}, {"z", q_FB.z()}, {"w", q_FB.w()}}}}}};
  return message.dump();
}

}  // namespace qs
