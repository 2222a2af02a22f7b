#include "core/record/mcap_export.h"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>

#include "core/record/foxglove.h"
#include "core/record/mcap_writer.h"

namespace qs {
namespace {

// Short JSON schemas of our JSON channels (Foxglove shows a channel's fields from them).
std::string ObjectSchema(const std::string& title, const std::string& properties) {
  return R"({"$schema":"https://json-schema.org/draft/2020-12/schema","type":"object","title":")" + title +
         R"(","properties":{)" + properties + "}}";
}

std::uint64_t Time(std::int64_t t_ns) { return static_cast<std::uint64_t>(std::max<std::int64_t>(t_ns, 0)); }

}  // namespace

McapExportStats ExportMcap(const SessionReader& session, const std::string& path) {
  McapExportStats stats;
  try {
    McapWriter w(path);
    const McapSchema image = FoxgloveCompressedImageSchema();
    const McapSchema pose = FoxglovePoseInFrameSchema();
    const std::uint16_t image_schema = w.AddSchema(image.name, image.encoding, image.data);
    const std::uint16_t pose_schema = w.AddSchema(pose.name, pose.encoding, pose.data);
    const std::uint16_t est_schema = w.AddSchema(
        "qs.Estimates", "jsonschema",
        ObjectSchema("qs.Estimates",
                     R"("index":{"type":"integer"},"t_ns":{"type":"integer"},"estimates":{"type":"array","items":{"type":"object","properties":{"source":{"type":"string"},"valid":{"type":"boolean"},"h_m":{"type":"number"},"sigma_m":{"type":"number"},"reason":{"type":"string"}}}},"fusion_warning":{"type":"string"})"));
    const std::uint16_t tracks_schema = w.AddSchema(
        "qs.Tracks", "jsonschema",
        ObjectSchema("qs.Tracks", R"("index":{"type":"integer"},"left":{"type":"object"},"right":{"type":"object"})"));
    const std::uint16_t vehicle_schema = w.AddSchema(
        "qs.Vehicle", "jsonschema",
        ObjectSchema("qs.Vehicle",
                     R"("p_WB":{"type":"array"},"v_WB_W":{"type":"array"},"q_WB":{"type":"array"},"command_h_m":{"type":"number"},"flown_h_m":{"type":"number"})"));
    const std::uint16_t event_schema = w.AddSchema(
        "qs.Event", "jsonschema",
        ObjectSchema("qs.Event", R"("t_ns":{"type":"integer"},"kind":{"type":"string"},"detail":{"type":"string"})"));
    const std::uint16_t left = w.AddChannel(image_schema, "/camera/left", "json");
    const std::uint16_t right = w.AddChannel(image_schema, "/camera/right", "json");
    const std::uint16_t pose_true = w.AddChannel(pose_schema, "/pose/true", "json");
    const std::uint16_t pose_est = w.AddChannel(pose_schema, "/pose/estimated", "json");
    const std::uint16_t est = w.AddChannel(est_schema, "/estimates", "json");
    const std::uint16_t tracks = w.AddChannel(tracks_schema, "/tracks", "json");
    const std::uint16_t vehicle = w.AddChannel(vehicle_schema, "/vehicle", "json");
    const std::uint16_t events = w.AddChannel(event_schema, "/events", "json");
    stats.channels = 8;
    auto put = [&](std::uint16_t ch, std::int64_t t, const std::string& text) {
      w.Write(ch, Time(t), Time(t), text.data(), text.size());
      ++stats.messages;
    };
    // Frames, in time order, one at a time (the file is never read whole).
    std::optional<std::int64_t> first = session.first_frame_t_ns();
    if (first) {
      std::int64_t t = *first - 1;
      while (std::optional<RecordedFrame> f = session.ReadFrameAfter(t)) {
        t = f->pair.t_ns;
        if (f->has_images) {
          for (int side = 0; side < 2; ++side) {
            const auto& jpeg = side == 0 ? f->pair.left_jpeg : f->pair.right_jpeg;
            std::vector<std::uint8_t> bytes;
            std::string format = "jpeg";
            if (jpeg) {
              bytes = *jpeg;
            } else {  // lossless frames: PNG, lossless too
              cv::imencode(".png", side == 0 ? f->pair.left : f->pair.right, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1});
              format = "png";
            }
            const std::int64_t ts = side == 0 ? f->pair.t_left_ns : f->pair.t_right_ns;
            put(side == 0 ? left : right, t, CompressedImageJson(Time(ts), side == 0 ? "camera_left" : "camera_right", bytes, format));
          }
        }
        const Eigen::Quaterniond q(f->pair.attitude.R_WB);
        if (f->pair.truth)
          put(pose_true, t,
              PoseInFrameJson(Time(t), "world", f->pair.truth->X_WS.translation(), Eigen::Quaterniond(f->pair.truth->X_WS.rotation())));
        if (const std::optional<RecordedEstimates> e = session.ReadEstimates(t); e && e->p_WS_estimated)
          put(pose_est, t, PoseInFrameJson(Time(t), "world", *e->p_WS_estimated, q));
      }
    }
    const std::pair<const char*, std::uint16_t> json_channels[] = {
        {channel::kEstimates, est}, {channel::kTracks, tracks}, {channel::kVehicle, vehicle}, {channel::kEvents, events}};
    for (const auto& [name, ch] : json_channels)
      for (const auto& [t, text] : session.ReadRange(name, INT64_MIN, INT64_MAX)) put(ch, t, text);
    w.Close();
  } catch (const SessionError&) {
    throw;
  } catch (const std::exception& e) {
    throw SessionError(path + ": " + e.what());
  }
  return stats;
}

}  // namespace qs
