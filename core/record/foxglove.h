// Foxglove well-known schemas and their JSON messages (issue 16), for MCAP channels with
// message encoding "json" and schema encoding "jsonschema" (McapWriter).
//
// The schema texts follow foxglove/schemas (schemas/jsonschema/*.json): same titles, fields,
// types and bounds. The builders return one message as JSON text:
//   timestamps as {"sec", "nsec"} (t_ns split, both non-negative), byte fields as standard
//   base64 with padding (RFC 4648 section 4), as the schemas' "contentEncoding": "base64" says.
// Throws std::invalid_argument on input that would make a message Foxglove cannot show (the
// argument named): an unknown image format, image bytes that do not match width/height/step,
// a non-finite position, a quaternion that is not unit length.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace qs {

// A schema as McapWriter::AddSchema takes it.
struct McapSchema {
  std::string name;      // e.g. "foxglove.CompressedImage"
  std::string encoding;  // "jsonschema"
  std::string data;      // the JSON schema text
};

McapSchema FoxgloveCompressedImageSchema();
McapSchema FoxgloveRawImageSchema();
McapSchema FoxglovePoseInFrameSchema();

// Standard base64 (RFC 4648, section 4: alphabet A-Z a-z 0-9 + /, '=' padding, no line breaks).
std::string Base64Encode(const std::uint8_t* data, std::size_t size);
std::string Base64Encode(const std::vector<std::uint8_t>& data);

// foxglove.CompressedImage. format: "jpeg", "png" or "webp"; data: the encoded file's bytes.
std::string CompressedImageJson(std::uint64_t t_ns, const std::string& frame_id,
                                const std::vector<std::uint8_t>& data, const std::string& format);

// foxglove.RawImage. encoding: a Foxglove name such as "bgr8" or "mono8"; step: bytes per row;
// data.size() must be step * height_px.
std::string RawImageJson(std::uint64_t t_ns, const std::string& frame_id, std::uint32_t width_px,
                         std::uint32_t height_px, const std::string& encoding,
                         std::uint32_t step_bytes, const std::vector<std::uint8_t>& data);

// foxglove.PoseInFrame: the pose of a body B in frame F = frame_id, position p_FB [m] and
// orientation q_FB (unit quaternion, written as x, y, z, w).
std::string PoseInFrameJson(std::uint64_t t_ns, const std::string& frame_id,
                            const Eigen::Vector3d& p_FB, const Eigen::Quaterniond& q_FB);

}  // namespace qs
