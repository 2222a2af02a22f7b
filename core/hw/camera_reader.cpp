#include "core/hw/camera_reader.h"

namespace qs {

std::int64_t FrameSignal::generation() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return generation_;
}

void FrameSignal::Notify() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++generation_;
  }
  cv_.notify_all();
}

bool FrameSignal::WaitChange(std::int64_t seen,
                             std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_until(lock, deadline, [&] { return generation_ != seen; });
}

CameraReader::CameraReader(std::unique_ptr<Camera> camera, std::string role, FrameSignal* signal,
                           bool open, double retry_s)
    : camera_(std::move(camera)),
      role_(std::move(role)),
      camera_name_(camera_->name()),
      signal_(signal),
      retry_s_(retry_s),
      open_(open) {
  if (open_) {
    ever_open_ = true;
    details_ = camera_->details();
    fps_ = camera_->fps();
  }
}

CameraReader::~CameraReader() {
  Stop();
}

void CameraReader::Start() {
  if (!worker_.joinable()) worker_ = std::thread([this] { Run(); });
}

void CameraReader::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  camera_->Cancel();
  if (worker_.joinable()) worker_.join();
}

std::optional<CameraFrame> CameraReader::Take() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::optional<CameraFrame> f = std::move(slot_);
  slot_.reset();
  return f;
}

bool CameraReader::lost() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lost_;
}

bool CameraReader::ended() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ended_;
}

double CameraReader::fps() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return fps_;
}

void CameraReader::QueueControl(const std::string& control, double value) {
  std::lock_guard<std::mutex> lock(mutex_);
  controls_.emplace_back(control, value);
}

DeviceStatus CameraReader::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  DeviceStatus s;
  s.name = role_ + " " + camera_name_;
  s.kind = "camera";
  s.connected = open_ && !lost_;
  s.frames = frames_;
  s.dropped = dropped_;
  s.reconnects = reconnects_;
  s.last_error = last_error_;
  if (recent_.size() >= 2) {
    const double span = std::chrono::duration<double>(recent_.back() - recent_.front()).count();
    if (span > 0) s.frames_per_s = static_cast<double>(recent_.size() - 1) / span;
  }
  s.details = details_;
  if (ended_)
    s.details.emplace_back("state", "ended");
  else if (lost_)
    s.details.emplace_back("state", "lost, retrying every " +
                                        std::to_string(static_cast<int>(retry_s_ * 1000)) + " ms");
  return s;
}

bool CameraReader::WaitRetry() {
  std::unique_lock<std::mutex> lock(mutex_);
  return !stop_cv_.wait_for(lock, std::chrono::duration<double>(retry_s_), [&] { return stop_; });
}

void CameraReader::Run() {
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_) return;
    }
    if (!open_) {
      const std::string error = camera_->Open();
      std::lock_guard<std::mutex> lock(mutex_);
      if (error.empty()) {
        open_ = true;
        if (ever_open_) ++reconnects_;
        ever_open_ = true;
        lost_ = false;
        details_ = camera_->details();
        fps_ = camera_->fps();
      } else {
        lost_ = true;
        last_error_ = error;
      }
    }
    if (!open_) {
      signal_->Notify();
      if (!WaitRetry()) return;
      continue;
    }
    std::vector<std::pair<std::string, double>> controls;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      controls.swap(controls_);
    }
    for (const auto& [control, value] : controls) {
      const std::string answer = camera_->SetControl(control, value);
      std::lock_guard<std::mutex> lock(mutex_);
      if (!answer.empty()) last_error_ = answer;
    }
    CameraFrame frame;
    std::string error;
    const CameraRead r = camera_->Read(&frame, &error);
    const auto now = std::chrono::steady_clock::now();
    if (r == CameraRead::kFrame) {
      frame.handoff_ns =
          std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
      std::lock_guard<std::mutex> lock(mutex_);
      if (slot_) ++dropped_;
      slot_ = std::move(frame);
      ++frames_;
      if (frames_ == 1 || details_.empty()) details_ = camera_->details();
      recent_.push_back(now);
      while (recent_.size() > 30) recent_.pop_front();
    } else if (r == CameraRead::kEnd) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ended_ = true;
      }
      signal_->Notify();
      return;
    } else {
      camera_->Close();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        open_ = false;
        lost_ = true;
        last_error_ = error;
        recent_.clear();
      }
      signal_->Notify();
      if (!WaitRetry()) return;
      continue;
    }
    signal_->Notify();
  }
}

}  // namespace qs
