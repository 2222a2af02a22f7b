// The session file (docs/session_format.md): one SQLite 3 database per recorded session, in the
// shape of ROS 2's rosbag2 sqlite3 storage. This header holds what the writer, the reader, the
// replay source and the exports share: the schema version, the channels, the message types and
// their encodings.
//
// Tables:
//   session(key TEXT PRIMARY KEY, value TEXT)        schema_version, program_version, source,
//                                                    rig, config (YAML), calibration, started_utc,
//                                                    frames (the encoding asked); at close also
//                                                    ended_utc, frames_written, frames_dropped
//   channels(id INTEGER PRIMARY KEY, name TEXT UNIQUE, type TEXT, encoding TEXT, schema TEXT)
//   messages(id INTEGER PRIMARY KEY, channel INTEGER, t_ns INTEGER, crc32 INTEGER, data BLOB)
//   INDEX messages_channel_t ON messages(channel, t_ns)
// crc32 is zlib's CRC-32 of data; a reader that finds it wrong drops the message and says so.
//
// Channels (name: type, encoding):
//   /frames          qs.FramePair      qsframe  "QSFP", u32 LE header length, a JSON header (times,
//                                               encoders, attitude, the images' codec and sizes),
//                                               then the left and the right image bytes
//   /estimates       qs.Estimates      json     every estimate of the frame (value, sigma, valid,
//                                               reason), the fusion warning, the landmark and the
//                                               estimated rig position
//   /tracks          qs.Tracks         json     each camera's tracker output
//   /pipeline/state  qs.PipelineState  json     the pipeline state after the frame (a checkpoint:
//                                               a seek restores it)
//   /truth           qs.Truth          json     simulated sources: poses, heights, disk images
//   /vehicle         qs.Vehicle        json     simulated flights: true state, commands, what was flown
//   /config          qs.Config         yaml     the effective config, at the start and at each change
//   /events          qs.Event          json     operator and recorder events (HSV changes, pauses,
//                                               dropped frames, a source that ended)
// Times: t_ns of the source's clock (the FramePair's), the same for every message of one frame.
#pragma once

#include "core/base/input_error.h"

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/estimation/height_estimate.h"
#include "core/frames/frame_pair.h"
#include "core/pipeline/pipeline.h"
#include "core/vision/tracker.h"

namespace qs {

// Version of the tables and message layouts; a reader refuses a file with a larger one.
constexpr int kSessionSchemaVersion = 1;

// A session that cannot be opened, read or written; the message names the file and what is wrong.
class SessionError : public InputError {
 public:
  using InputError::InputError;
};

namespace channel {
inline constexpr const char* kFrames = "/frames";
inline constexpr const char* kEstimates = "/estimates";
inline constexpr const char* kTracks = "/tracks";
inline constexpr const char* kState = "/pipeline/state";
inline constexpr const char* kTruth = "/truth";
inline constexpr const char* kVehicle = "/vehicle";
inline constexpr const char* kConfig = "/config";
inline constexpr const char* kEvents = "/events";
}  // namespace channel

struct ChannelSpec {
  std::string name, type, encoding, schema;
};
// Every channel of kSessionSchemaVersion, in id order (ids 1..n).
const std::vector<ChannelSpec>& SessionChannels();

// What the session table holds.
struct SessionInfo {
  int schema_version = kSessionSchemaVersion;
  std::string program_version;  // QS_VERSION of the writer
  std::string source;           // the frame source's name
  RigKind rig = RigKind::kStereo;
  std::string config_yaml;      // the effective config at the start
  std::string calibration;      // the calibration file's text ("" none: the config's rig)
  std::string started_utc;      // ISO 8601, wall clock
  std::string frames;           // the frame encoding asked ("lossless", "jpeg:90", "none")
  // Written at close (absent after a crash).
  std::string ended_utc;
  std::int64_t frames_written = -1, frames_dropped = -1;
};

// One frame as recorded: its pair (images decoded, or empty when they were not recorded) and
// the frame's number in the session (0, 1, ... in order).
struct RecordedFrame {
  std::int64_t index = 0;
  FramePair pair;
  bool has_images = false;   // false: dropped by the recorder, or a --frames none session
  std::string codec;         // of the stored images
  std::size_t stored_bytes = 0;
};

// What the pipeline said of one frame.
struct RecordedEstimates {
  std::int64_t index = 0;
  std::int64_t t_ns = 0;
  std::vector<HeightEstimate> estimates;  // the snapshot's, in its order
  std::string fusion_warning;
  std::optional<Eigen::Vector3d> p_SL, p_WS_estimated;
  std::vector<std::string> warnings;
  double latency_ms = 0.0;
};

struct RecordedTrack {
  bool found = false;
  TrackState state = TrackState::kSearching;
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero(), sigma_px = Eigen::Vector2d::Zero();
  double radius_px = 0.0, area_px2 = 0.0;
  cv::Rect roi;
  bool used_full_frame = false;
};
struct RecordedTracks {
  std::int64_t index = 0;
  std::int64_t t_ns = 0;
  RecordedTrack left, right;
};

struct RecordedEvent {
  std::int64_t t_ns = 0;
  std::string kind;    // "hsv", "config", "pause", "resume", "dropped", "note", ...
  std::string detail;  // one line
};

// JSON (and the frame layout) of each message type. The From* functions throw SessionError
// naming the channel and the field for a message that does not parse.
std::string EstimatesToJson(const RecordedEstimates& e);
RecordedEstimates EstimatesFromJson(const std::string& json);
RecordedEstimates RecordedEstimatesOf(std::int64_t index, const PipelineSnapshot& snap);

std::string TracksToJson(const RecordedTracks& t);
RecordedTracks TracksFromJson(const std::string& json);
RecordedTracks RecordedTracksOf(std::int64_t index, const PipelineSnapshot& snap);

// The pipeline state after a frame, without the dense disparity map (display only: a restored
// state computes a new one on its next dense frame).
std::string PipelineStateToJson(std::int64_t index, std::int64_t t_ns, const PipelineState& state);
PipelineState PipelineStateFromJson(const std::string& json, std::int64_t* index = nullptr);

std::string TruthToJson(std::int64_t index, std::int64_t t_ns, const FramePairTruth& truth);
FramePairTruth TruthFromJson(const std::string& json);

std::string VehicleToJson(std::int64_t index, std::int64_t t_ns, const VehicleSample& v);
VehicleSample VehicleFromJson(const std::string& json);

std::string EventToJson(const RecordedEvent& e);
RecordedEvent EventFromJson(const std::string& json);

// The /frames message: the header and the stored image bytes (already encoded).
struct FrameMessageHeader {
  std::int64_t index = 0;
  std::int64_t t_ns = 0, t_left_ns = 0, t_right_ns = 0;
  RigKind rig = RigKind::kStereo;
  std::optional<HeadAngles> measured;
  AttitudeSample attitude;
  std::string codec = "none";  // "none": no images (dropped, or not recorded)
  int width = 0, height = 0;
  std::size_t left_bytes = 0, right_bytes = 0;
  bool dropped = false;        // the recorder could not keep up and left the images out
  // FramePair::left_jpeg_quality/right_jpeg_quality of the live frame (0: none or unknown;
  // absent in older files: 0). A replay takes them for images stored lossless; images stored
  // as JPEG get theirs from the stored bytes (session_reader.h).
  int left_jpeg_quality = 0, right_jpeg_quality = 0;
};
std::vector<std::uint8_t> PackFrameMessage(const FrameMessageHeader& header, const std::vector<std::uint8_t>& left,
                                           const std::vector<std::uint8_t>& right);
// Splits a /frames message; the image bytes are views into `data`. Throws SessionError.
struct FrameMessageView {
  FrameMessageHeader header;
  const std::uint8_t* left = nullptr;
  const std::uint8_t* right = nullptr;
};
FrameMessageView UnpackFrameMessage(const std::uint8_t* data, std::size_t size);

// zlib CRC-32 of a message's bytes.
std::uint32_t MessageCrc(const void* data, std::size_t size);

// ISO 8601 UTC of the wall clock now ("2026-12-18T10:42:07Z").
std::string UtcNow();

}  // namespace qs
