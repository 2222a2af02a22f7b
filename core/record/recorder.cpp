#include "core/record/recorder.h"

namespace qs {

namespace {
SessionInfo WithConfig(SessionInfo info, const Config& config) {
  if (info.config_yaml.empty()) info.config_yaml = ConfigToYaml(config);
  return info;
}
}  // namespace

Recorder::Recorder(const std::string& path, SessionInfo info, const Config& config, const SessionWriterOptions& options)
    : writer_(path, WithConfig(std::move(info), config), options) {}

Recorder::~Recorder() { Close(); }

void Recorder::OnAttach(std::int64_t t_ns, const Config& config, const PipelineState& before) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!open_) return;
  writer_.Write(channel::kConfig, t_ns, ConfigToYaml(config));
  before_first_ = before;
}

void Recorder::OnFrame(const FramePair& pair, const PipelineSnapshot& snap, const PipelineState& after) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!open_) return;
  if (has_last_ && pair.t_ns <= last_t_ns_) {
    ++out_of_order_;
    return;
  }
  const std::int64_t index = frames_++;
  const std::int64_t t = pair.t_ns;
  if (before_first_) {
    // The state a straight play of this session starts from, just before its first frame.
    writer_.Write(channel::kState, t - 1, PipelineStateToJson(-1, t - 1, *before_first_));
    before_first_.reset();
  }
  writer_.WriteFrame(index, pair);
  writer_.Write(channel::kEstimates, t, EstimatesToJson(RecordedEstimatesOf(index, snap)));
  writer_.Write(channel::kTracks, t, TracksToJson(RecordedTracksOf(index, snap)));
  writer_.Write(channel::kState, t, PipelineStateToJson(index, t, after));
  if (pair.truth) writer_.Write(channel::kTruth, t, TruthToJson(index, t, *pair.truth));
  if (pair.vehicle) writer_.Write(channel::kVehicle, t, VehicleToJson(index, t, *pair.vehicle));
  last_t_ns_ = t;
  has_last_ = true;
}

void Recorder::OnConfig(std::int64_t t_ns, const Config& config) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!open_) return;
  writer_.Write(channel::kConfig, t_ns, ConfigToYaml(config));
}

void Recorder::OnEvent(std::int64_t t_ns, const std::string& kind, const std::string& detail) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!open_) return;
  writer_.Write(channel::kEvents, t_ns, EventToJson({t_ns, kind, detail}));
}

void Recorder::OnSourceEnd(const std::string& why) { Close(why); }

bool Recorder::Close(const std::string& why) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (open_) {
      const SessionWriterStats s = writer_.stats();
      if (s.frames_dropped > 0)
        writer_.Write(channel::kEvents, last_t_ns_,
                      EventToJson({last_t_ns_, "dropped", std::to_string(s.frames_dropped) + " frames without images"}));
      writer_.Write(channel::kEvents, last_t_ns_, EventToJson({last_t_ns_, "end", why}));
      open_ = false;
      ended_ = why;
    }
  }
  return writer_.Close();
}

RecorderStatus Recorder::status() const {
  RecorderStatus s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s.open = open_;
    s.ended = ended_;
    s.frames = frames_;
    s.out_of_order = out_of_order_;
  }
  s.path = writer_.path();
  s.writer = writer_.stats();
  return s;
}

}  // namespace qs
