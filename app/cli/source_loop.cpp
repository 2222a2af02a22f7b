#include "app/cli/source_loop.h"
#include "app/cli/interrupt.h"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>

#include "app/cli/command.h"
#include "core/pipeline/devices.h"
#include "core/hw/spec_options.h"
#include "hw/station_sources.h"

namespace qs::cli {
namespace {

}  // namespace

void AddLiveSourceFlags(CLI::App* command, std::string* cameras, std::string* calib, std::string* hid) {
  command->add_option("--cameras", *cameras, "--source cameras or heads: the two cameras, indices or /dev/video paths");
  if (calib)
    command->add_option("--calib", *calib,
                        "a live stereo source (cameras, videos, video, images): the calibration, an OpenCV file or "
                        "two ROS camera_info files L.yaml,R.yaml");
  command->add_option("--hid", *hid,
                      "--source heads: the pan-tilt controller, /dev/hidrawN, serial=S, auto (the only one) or sim");
}

void RegisterCliSources(SourceRegistry* registry) { RegisterStationSources(registry, AssetsDir()); }

std::string ComposeSourceSpec(const std::string& source, const std::string& cameras, const std::string& calib,
                              const std::string& hid) {
  const SourceSpec parsed = SourceSpec::Parse(source);
  const bool live = parsed.kind == "cameras" || parsed.kind == "heads" || parsed.kind == "videos" ||
                    parsed.kind == "video" || parsed.kind == "images";
  if (!live) {
    if (!cameras.empty()) throw std::invalid_argument("--cameras: only for --source cameras or heads");
    if (!calib.empty()) throw std::invalid_argument("--calib: only for a live source (cameras, heads, videos, video, images)");
    if (!hid.empty()) throw std::invalid_argument("--hid: only for --source heads");
    return source;
  }
  SpecOptions o = SpecOptions::Parse(parsed.kind, parsed.argument);
  if (!hid.empty()) {
    if (parsed.kind != "heads") throw std::invalid_argument("--hid: only for --source heads");
    if (o.has("hid") || o.has("serial"))
      throw std::invalid_argument("--hid: the source already names its device ('" + source + "')");
    if (hid.rfind("serial=", 0) == 0) {
      o.set("serial", hid.substr(7));
    } else {
      o.set("hid", hid);
    }
  }
  if (!cameras.empty()) {
    if (parsed.kind == "cameras") {
      if (!o.items().empty()) throw std::invalid_argument("--cameras: the source already names its cameras ('" + source + "')");
      std::vector<std::string> items;
      std::string item;
      for (char c : cameras + ",") {
        if (c == ',') {
          if (item.empty()) throw std::invalid_argument("--cameras: expected A,B (indices or /dev/video paths), got '" + cameras + "'");
          items.push_back(item);
          item.clear();
        } else {
          item += c;
        }
      }
      o.set_items(items);
    } else if (parsed.kind == "heads") {
      if (o.has("cameras")) throw std::invalid_argument("--cameras: the source already names its cameras ('" + source + "')");
      o.set("cameras", cameras);
    } else {
      throw std::invalid_argument("--cameras: only for --source cameras or heads");
    }
  }
  if (!calib.empty()) {
    if (o.has("calib")) throw std::invalid_argument("--calib: the source already names its calibration ('" + source + "')");
    o.set("calib", calib);
  }
  const std::string arg = o.ToString();
  return arg.empty() ? parsed.kind : parsed.kind + ":" + arg;
}

int ForEachPair(const std::string& command, const SourceSpec& spec, const Config& config,
                const SourceLoopLimits& limits, const std::function<bool(const FramePair&)>& on_pair,
                const std::function<void(const FrameSource&)>& on_open, bool* interrupted) {
  auto fail = [&](const std::string& message) {
    std::cerr << "quadsight-cli " << command << ": " << message << "\n";
    return 2;
  };
  SourceRegistry registry;
  RegisterCliSources(&registry);
  std::unique_ptr<FrameSource> source;
  try {
    source = registry.Make(spec, config);
  } catch (const std::exception& e) {
    std::string what = e.what();
    if (what.rfind("source: ", 0) == 0) what = what.substr(8);  // the registry's own prefix
    return fail("--source: " + what);
  }
  if (on_open) {
    try {
      on_open(*source);
    } catch (const std::exception& e) {
      return fail(source->name() + ": " + e.what());
    }
  }
  InterruptScope interrupt;
  const bool progress = isatty(STDERR_FILENO) != 0;
  using Clock = std::chrono::steady_clock;
  Clock::time_point last_pair = Clock::now();
  std::int64_t n = 0, t0 = 0;
  std::string waiting;
  // A live source's devices that are away (a controller unplugged or never there) are said once
  // per new error: the pairs may still come, without what that device adds.
  const auto* reporter = dynamic_cast<const DeviceReporter*>(source.get());
  std::map<std::string, std::string> said;
  auto report_devices = [&] {
    if (!reporter) return;
    for (const DeviceStatus& d : reporter->device_status()) {
      const std::string now = d.connected ? "" : d.last_error.empty() ? "not connected" : d.last_error;
      if (said[d.name] == now) continue;
      if (!now.empty()) std::cerr << command << ": " << d.name << ": " << now << " (retrying)\n";
      else if (!said[d.name].empty()) std::cerr << command << ": " << d.name << ": connected\n";
      said[d.name] = now;
    }
  };
  int rc = 0;
  while (!InterruptScope::Requested()) {
    std::optional<FramePair> pair;
    try {
      pair = source->Next();
    } catch (const FrameTimeout& e) {
      if (e.what() != waiting) {
        waiting = e.what();
        std::cerr << command << ": waiting: " << waiting << "\n";
      }
      if (std::chrono::duration<double>(Clock::now() - last_pair).count() > limits.wait_s) {
        rc = fail("no frame from " + source->name() + " for " + std::to_string(static_cast<int>(limits.wait_s)) +
                  " s: " + waiting);
        break;
      }
      continue;
    } catch (const std::exception& e) {
      rc = fail(source->name() + ": " + e.what());
      break;
    }
    if (!pair) break;
    last_pair = Clock::now();
    waiting.clear();
    if (n == 0) t0 = pair->t_ns;
    if (limits.duration_s > 0 && static_cast<double>(pair->t_ns - t0) * 1e-9 > limits.duration_s) break;
    if (!on_pair(*pair)) break;
    ++n;
    report_devices();
    if (progress && n % 30 == 0) std::fprintf(stderr, "\r%s: frame %lld", command.c_str(), static_cast<long long>(n));
    if (limits.frames > 0 && n >= limits.frames) break;
  }
  if (progress && n >= 30) std::fprintf(stderr, "\r");
  if (interrupted) *interrupted = InterruptScope::Requested();
  return rc;
}

}  // namespace qs::cli
