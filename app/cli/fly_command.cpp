// `quadsight-cli fly --scenario hover|staircase|step|figure17 --duration S [--params NAME]
//  [--vision stereo|vergence|fused|truth] [--config F] [--seed S] [--realism R] --out DIR`: the
// closed visual loop in simulation (core/sim/world.h), on the ideal or the realistic rig
// (simulation.realism, core/sim/realism.h). Writes DIR/trajectory.csv (100 Hz), DIR/estimates.csv
// (every camera frame, every source), DIR/summary.json, and the flight figures
// trajectory_xy.png, height.png and estimates.png.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "app/cli/command.h"
#include "app/cli/interrupt.h"
#include "app/number_options.h"
#include "core/base/atomic_file.h"
#include "core/dynamics/quad_params.h"
#include "core/geometry/rotation.h"
#include "core/base/number_format.h"
#include "core/io/plot.h"
#include "core/record/recorder.h"
#include "core/sim/faults.h"
#include "core/sim/realism.h"
#include "core/sim/world.h"

namespace qs::cli {
namespace {

struct FlyOptions {
  std::string scenario, vision = "fused", params, config_path, out_dir;
  std::string record_path, record_frames = "lossless";
  double duration_s = 0.0;
  std::optional<double> period_s;  // not given: the scenario's default cycle
  std::optional<std::int64_t> seed;  // not given: the config's
  std::optional<std::string> realism;  // not given: the config's simulation.realism
  std::vector<std::string> faults;  // --fault KIND@START[+DURATION][:TARGET][=MAGNITUDE] (core/sim/faults.h)
};

int Fail(const std::string& message) {
  std::cerr << "quadsight-cli fly: " << message << "\n";
  return 2;
}


struct ErrorStats {
  int n = 0, valid = 0;
  double se = 0, max_abs = 0;
  void Add(const HeightEstimate& e, double h_true) {
    ++n;
    if (!e.valid) return;
    ++valid;
    const double d = e.h_m - h_true;
    se += d * d;
    max_abs = std::max(max_abs, std::abs(d));
  }
};

std::string Num(double x) { return ShortestDecimal(x); }

int RunFly(const FlyOptions& o) {
  // The World runs its two rigs on two threads; OpenCV's own workers on top of that only add
  // contention on the small regions the trackers read (fly_bench: 16.7 -> 19.5 x real time).
  cv::setNumThreads(1);
  WorldOptions wo;
  wo.scenario = o.scenario;
  wo.duration_s = o.duration_s;
  wo.scenario_period_s = o.period_s.value_or(0.0);
  if (!ParseVisionMode(o.vision, &wo.vision))
    return Fail("--vision: expected stereo, vergence, fused or truth, got '" + o.vision + "'");
  try {
    wo.Validate();
  } catch (const std::invalid_argument& e) {
    return Fail(std::string("--") + e.what());
  }
  std::optional<Config> config = LoadConfigOrReport(o.config_path);
  if (!config) return 2;
  if (o.seed) config->simulation.seed = static_cast<std::uint64_t>(*o.seed);
  if (o.realism) {
    try {
      RealismProfile::Parse(*o.realism);
    } catch (const std::invalid_argument& e) {
      return Fail(std::string("--realism: ") + e.what());
    }
    config->simulation.realism = *o.realism;
  }
  for (const std::string& f : o.faults) {
    try {
      ParseFault(f);
    } catch (const std::invalid_argument& e) {
      return Fail(std::string("--fault: ") + e.what());
    }
    config->simulation.faults += (config->simulation.faults.empty() ? "" : ",") + f;
  }
  const std::string params_name = o.params.empty() ? config->quadrotor.params : o.params;
  QuadParams params;
  try {
    params = QuadParamsByName(params_name, AssetsDir());
  } catch (const std::exception& e) {
    return Fail(std::string("--params: ") + e.what());
  }
  const std::filesystem::path dir(o.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) return Fail("--out: cannot create the folder " + o.out_dir);
  // --record: the stereo rig's whole frames (the world then renders them whole), through the
  // station's pipeline, as the ground station records them (core/record/recorder.h).
  SessionWriterOptions record_options;
  if (!o.record_path.empty()) {
    try {
      record_options.frames = FrameEncoding::Parse(o.record_frames);
    } catch (const std::invalid_argument& e) {
      return Fail(std::string("--frames: ") + e.what());
    }
    wo.keep_images = record_options.frames.kind != FrameEncoding::Kind::kNone;
  }
  std::unique_ptr<World> world;
  try {
    world = std::make_unique<World>(*config, params, wo);
  } catch (const std::invalid_argument& e) {
    return Fail(e.what());
  }
  std::unique_ptr<Recorder> recorder;
  std::unique_ptr<Pipeline> station;
  PipelineState station_state;
  if (!o.record_path.empty()) {
    try {
      SessionInfo info;
      info.source = "fly:" + o.scenario + " (stereo), dynamics on " + o.vision;
      info.rig = RigKind::kStereo;
      recorder = std::make_unique<Recorder>(o.record_path, info, *config, record_options);
      PipelineOptions po;
      po.dense_disparity = false;
      po.poc_surface = false;
      station = std::make_unique<Pipeline>(*config, po);
      recorder->OnAttach(0, *config, station_state);
    } catch (const std::exception& e) {
      return Fail(std::string("--record: ") + e.what());
    }
  }

  // trajectory.csv, estimates.csv, summary.json and the figures are one group: they replace an
  // earlier run's together, once complete (also after Ctrl-C), or not at all.
  InterruptScope interrupt;
  AtomicFile traj_file((dir / "trajectory.csv").string()), est_file((dir / "estimates.csv").string()),
      js_file((dir / "summary.json").string());
  for (const AtomicFile* f : {&traj_file, &est_file, &js_file}) interrupt.Track(*f);
  std::ostream& traj = traj_file.stream();
  std::ostream& est = est_file.stream();
  traj << "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,wx_radps,wy_radps,wz_radps";
  for (std::size_t i = 0; i < params.rotors.size(); ++i) traj << ",rotor" << i + 1 << "_radps";
  traj << "\n";
  est << "t_s,source,h_est_m,sigma_m,h_true_m,valid,h_cmd_m\n";

  std::map<std::string, ErrorStats> stats;
  std::vector<double> t_frames, h_true, h_cmd;
  std::map<std::string, std::vector<double>> err_series;
  std::vector<double> xs, ys;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  int frames = 0, last_pct = -1;
  while (!world->done() && !InterruptScope::Requested()) {
    const WorldFrame& f = world->StepFrame();
    ++frames;
    if (recorder) {
      FramePair pair = f.stereo_pair;
      if (!wo.keep_images) {  // --frames none: the pair's times and attitude, no images
        pair.left.release();
        pair.right.release();
      }
      pair.vehicle = VehicleSampleOf(f, wo.vision);
      const PipelineSnapshot snap = station->Step(pair, &station_state);
      recorder->OnFrame(pair, snap, station_state);
    }
    const double t = 1e-9 * static_cast<double>(f.t_ns);
    t_frames.push_back(t);
    h_true.push_back(f.h_true_m);
    h_cmd.push_back(f.command.h_m);
    for (const HeightEstimate* e : {&f.stereo, &f.vergence, &f.monocular, &f.fused}) {
      const std::string name = HeightSourceName(e->source);
      est << Num(t) << "," << name << "," << (e->valid ? Num(e->h_m) : "") << "," << (e->valid ? Num(e->sigma_m) : "")
          << "," << Num(f.h_true_m) << "," << (e->valid ? 1 : 0) << "," << Num(f.command.h_m) << "\n";
      stats[name].Add(*e, f.h_true_m);
      err_series[name].push_back(e->valid ? e->h_m - f.h_true_m : NAN);
    }
    for (const auto& [ts, s] : world->TakeTrajectory()) {
      const EulerZyx e = EulerZyxFromRotation(s.q_WB.toRotationMatrix());
      traj << Num(ts) << "," << Num(s.p_WB.x()) << "," << Num(s.p_WB.y()) << "," << Num(s.p_WB.z()) << ","
           << Num(s.v_WB_W.x()) << "," << Num(s.v_WB_W.y()) << "," << Num(s.v_WB_W.z()) << "," << Num(e.roll) << ","
           << Num(e.pitch) << "," << Num(e.yaw) << "," << Num(s.w_WB_B.x()) << "," << Num(s.w_WB_B.y()) << ","
           << Num(s.w_WB_B.z());
      for (int i = 0; i < s.rotor_speed_radps.size(); ++i) traj << "," << Num(s.rotor_speed_radps[i]);
      traj << "\n";
      xs.push_back(s.p_WB.x());
      ys.push_back(s.p_WB.y());
    }
    const int pct = static_cast<int>(100 * world->time_s() / o.duration_s);
    if (pct != last_pct && pct % 5 == 0) {
      std::fprintf(stderr, "\rfly %s [%-20s] %3d%%", o.scenario.c_str(), std::string(static_cast<std::size_t>(pct / 5), '#').c_str(), pct);
      std::fflush(stderr);
      last_pct = pct;
    }
  }
  std::fprintf(stderr, "\n");
  if (recorder) {
    recorder->Close("the flight ended");
    const RecorderStatus rs = recorder->status();
    if (!rs.writer.error.empty()) return Fail("--record: " + rs.writer.error);
    std::fprintf(stderr, "recorded %s: %lld frames (%lld dropped), %.1f MB\n", o.record_path.c_str(),
                 static_cast<long long>(rs.frames), static_cast<long long>(rs.writer.frames_dropped),
                 static_cast<double>(rs.writer.file_bytes) / 1e6);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;  // both threads: one core's worth

  // The flight: true height against the command, after each command change has had 2 s to
  // settle; settling time: from a change until the error stays within 5 cm (to the next change).
  double se = 0, max_err = 0;
  int n = 0;
  std::vector<double> settling;
  std::size_t change = 0;
  for (std::size_t i = 0; i <= t_frames.size(); ++i) {
    const bool end = i == t_frames.size();
    if (end || (i > 0 && h_cmd[i] != h_cmd[i - 1])) {
      if (i > change && change > 0) {
        double settled_at = NAN;
        for (std::size_t k = i; k-- > change;) {
          if (std::abs(h_true[k] - h_cmd[k]) > 0.05) break;
          settled_at = t_frames[k] - t_frames[change];
        }
        settling.push_back(settled_at);
      }
      change = i;
      if (end) break;
    }
    if (t_frames[i] - t_frames[change] >= 2.0 || change == 0) {
      const double d = h_true[i] - h_cmd[i];
      se += d * d;
      max_err = std::max(max_err, std::abs(d));
      ++n;
    }
  }
  const double sim_s = world->time_s();
  const bool interrupted = InterruptScope::Requested();
  std::ostream& js = js_file.stream();
  const RealismProfile& realism = world->realism();
  std::string realism_effects;
  for (const std::string& e : realism.OnEffects()) realism_effects += (realism_effects.empty() ? "\"" : ", \"") + e + "\"";
  js << "{\n  \"scenario\": \"" << o.scenario << "\",\n  \"vision\": \"" << o.vision << "\",\n  \"params\": \"" << params_name
     << "\",\n  \"realism\": \"" << realism.Name() << "\",\n  \"realism_effects\": [" << realism_effects
     << "],\n  \"duration_s\": " << Num(sim_s) << ",\n  \"interrupted\": " << (interrupted ? "true" : "false")
     << ",\n  \"frames\": " << frames << ",\n  \"wall_s\": " << Num(wall)
     << ",\n  \"real_time_factor\": " << (wall > 0 ? Num(sim_s / wall) : "null") << ",\n  \"cpu_s\": " << Num(cpu)
     << ",\n  \"real_time_factor_one_core\": " << (cpu > 0 ? Num(sim_s / cpu) : "null") << ",\n  \"flight\": {\"height_rmse_m\": "
     << (n ? Num(std::sqrt(se / n)) : "null") << ", \"max_error_m\": " << (n ? Num(max_err) : "null")
     << ", \"scored_frames\": " << n << ", \"settling_times_s\": [";
  for (std::size_t i = 0; i < settling.size(); ++i) js << (i ? ", " : "") << (std::isfinite(settling[i]) ? Num(settling[i]) : "null");
  js << "]},\n  \"estimates\": {";
  bool first = true;
  for (const auto& [name, s] : stats) {
    js << (first ? "\n" : ",\n") << "    \"" << name << "\": {\"n\": " << s.n << ", \"n_valid\": " << s.valid
       << ", \"rmse_m\": " << (s.valid ? Num(std::sqrt(s.se / s.valid)) : "null") << ", \"max_error_m\": " << (s.valid ? Num(s.max_abs) : "null") << "}";
    first = false;
  }
  js << "\n  }\n}\n";

  // The figures join the group: rendered into temporaries that a second Ctrl-C removes, committed
  // with the tables and the summary.
  std::vector<std::unique_ptr<AtomicFile>> figures;
  auto figure = [&](const std::string& name, const std::vector<PlotSeries>& series, const PlotOptions& options) {
    figures.push_back(std::make_unique<AtomicFile>((dir / name).string()));
    interrupt.Track(*figures.back());
    std::vector<uchar> png;
    if (!cv::imencode(".png", RenderPlot(series, options), png)) throw OutputError((dir / name).string() + ": cannot encode the PNG");
    figures.back()->stream().write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  };
  try {
    PlotSeries path, mark;
    path.label = "flown (true position of the body)";
    path.x = xs;
    path.y = ys;
    path.color = cv::Scalar(200, 100, 30);
    mark.label = "landmark";
    mark.x = {0.0};
    mark.y = {0.0};
    mark.line = false;
    mark.marker = PlotMarker::kCircle;
    mark.color = cv::Scalar(40, 30, 200);
    PlotOptions po;
    po.title = "Trajectory from above (" + o.scenario + ", vision " + o.vision + ")";
    po.x_label = "x (m)";
    po.y_label = "y (m)";
    po.equal_aspect = true;
    po.legend_position = "upper right";
    figure("trajectory_xy.png", {path, mark}, po);

    PlotSeries ht, hc;
    ht.label = "true height";
    ht.x = hc.x = t_frames;
    ht.y = h_true;
    ht.color = cv::Scalar(30, 30, 30);
    hc.label = "commanded";
    hc.y = h_cmd;
    hc.dashed = true;
    hc.color = cv::Scalar(40, 30, 200);
    PlotOptions ph;
    ph.title = "Height against time (" + o.scenario + ", vision " + o.vision + ")";
    ph.x_label = "t (s)";
    ph.y_label = "height of the rig (m)";
    ph.legend_position = "lower right";
    figure("height.png", {ht, hc}, ph);

    std::vector<PlotSeries> es;
    const std::map<std::string, cv::Scalar> colors{{"stereo", {200, 100, 30}},
                                                   {"vergence", {30, 130, 240}},
                                                   {"monocular", {60, 160, 60}},
                                                   {"fused", {150, 50, 150}}};
    for (const auto& [name, v] : err_series) {
      PlotSeries s;
      s.label = name + " - truth";
      s.x = t_frames;
      s.y = v;
      s.color = colors.at(name);
      s.thickness = name == "fused" ? 2 : 1;
      es.push_back(s);
    }
    PlotOptions pe;
    pe.title = "Each estimate minus the truth (" + o.scenario + ")";
    pe.x_label = "t (s)";
    pe.y_label = "height error (m)";
    pe.legend_position = "outside right";
    pe.width_px = 1200;
    figure("estimates.png", es, pe);
  } catch (const std::exception& e) {
    return Fail(e.what());
  }
  std::vector<AtomicFile*> group{&traj_file, &est_file, &js_file};
  for (const auto& f : figures) group.push_back(f.get());
  CommitAll(group);
  // Never "nan": a flight too short to score, or with no valid estimate, says so.
  char rmse[64], fused[64];
  if (n) std::snprintf(rmse, sizeof rmse, "%.3f m", std::sqrt(se / n));
  else std::snprintf(rmse, sizeof rmse, "n/a (no frame 2 s after a command)");
  const ErrorStats& fs = stats["fused"];
  if (fs.valid) std::snprintf(fused, sizeof fused, "%.4f m (%d of %d frames valid)", std::sqrt(fs.se / fs.valid), fs.valid, fs.n);
  else std::snprintf(fused, sizeof fused, "n/a (no valid estimate in %d frames)", fs.n);
  std::printf("fly %s, vision %s, %s: %.1f s simulated in %.1f s (x%.1f real time, x%.1f on one core); height RMSE "
              "%s; fused estimate RMSE %s -> %s\n",
              o.scenario.c_str(), o.vision.c_str(), (params_name + (realism.AnyOn() ? ", rig " + realism.Name() : "")).c_str(), sim_s, wall, wall > 0 ? sim_s / wall : 0.0,
              cpu > 0 ? sim_s / cpu : 0.0, rmse, fused, o.out_dir.c_str());
  if (interrupted) {
    std::fprintf(stderr, "quadsight-cli fly: interrupted after %d frames (%.2f s of %.2f s simulated); wrote complete files for them\n",
                 frames, sim_s, o.duration_s);
    return kInterruptedExit;
  }
  return 0;
}

}  // namespace

void RegisterFlyCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<FlyOptions>();
  CLI::App* cmd = app.add_subcommand("fly", "Closed-loop flight in simulation: trajectory.csv, estimates.csv, "
                                            "summary.json and flight figures in --out");
  cmd->add_option("--scenario", o->scenario, "hover, staircase, step or figure17")->required();
  NumberRange duration = NumberRange::Between(0.0, 86400.0, "s");
  duration.min_inclusive = false;
  app::AddNumber(cmd, "--duration", &o->duration_s, duration, "simulated time")->required();
  NumberRange period = NumberRange::Between(0.0, 86400.0, "s");
  period.min_inclusive = false;
  app::AddNumber(cmd, "--period", &o->period_s, period,
                  "cycle of the scenario, after which it repeats; default 36: the staircase climbs 0.5 to "
                  "4.5 m in 4 s steps, the step is up from 12 s to 36 s (the ground station flies the same)");
  cmd->add_option("--params", o->params, "quadrotor parameter set: paper, cf2x, hummingbird (default: the config's)");
  cmd->add_option("--vision", o->vision, "what the controller flies on: stereo, vergence, fused (default) or truth");
  cmd->add_option("--config", o->config_path, "configuration (default built-in)");
  app::AddInteger(cmd, "--seed", &o->seed, NumberRange::Integer(0, std::nullopt),
                  "seed of the sensor noise (default: the config's)");
  std::string effects;
  for (const std::string& e : RealismProfile::EffectNames()) effects += (effects.empty() ? "" : ", ") + e;
  cmd->add_option("--realism", o->realism,
                  "rig flown: ideal, realistic, or realistic-rig effects comma-separated (" + effects +
                      "); default: the config's simulation.realism (docs/error_budget.md)");
  cmd->add_option("--fault", o->faults,
                  "inject a fault in flight, KIND@START[+DURATION][:TARGET][=MAGNITUDE] (repeatable; docs/faults.md)");
  cmd->add_option("--out", o->out_dir, "folder for the outputs")->required();
  cmd->add_option("--record", o->record_path, "also record the flight as a session file (.qsdb)");
  cmd->add_option("--frames", o->record_frames, "with --record: lossless (default), jpeg[:Q] or none");
  cmd->callback([&action, o] { action = [o] { return RunFly(*o); }; });
}

}  // namespace qs::cli
