// `quadsight-cli sweep --system stereo|vergence|monocular|fused|all --heights A:B:STEP --frames N
//  [--profile default|paper|realistic] [--budget] [--lighting indoor|outdoor] [--seed S] [--threads T] --out DIR`:
// the paper's Figure 15 headless (core/sim/hover_sweep.h). Writes DIR/sweep.csv and DIR/sweep.png
// (RMSE against height for each system, a band of the RMSE's own statistical uncertainty, the
// reported sigma dashed, the paper's points overlaid), with a progress bar on stderr.
// --budget (realistic profile only): the error budget (RunErrorBudget, docs/error_budget.md),
// DIR/budget.csv, DIR/budget.md (the tables of docs/error_budget.md) and DIR/budget.png (per
// system, each effect's share of the variance, stacked).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "app/cli/command.h"
#include "app/cli/interrupt.h"
#include "app/number_options.h"
#include "core/base/atomic_file.h"
#include "core/io/plot.h"
#include "core/sim/hover_sweep.h"

namespace qs::cli {
namespace {

struct SweepCommandOptions {
  std::string system = "all", heights = "0.5:4.5:0.25", profile = "default", lighting, config_path, out_dir;
  std::optional<int> frames;  // default 50 (the budget: 20)
  std::optional<int> flights;  // realistic profile: flights per height (default 10)
  bool budget = false;
  std::int64_t seed = 1;
  int threads = 0;  // 0: all cores
};

int Fail(const std::string& message) {
  std::cerr << "quadsight-cli sweep: " << message << "\n";
  return 2;
}

bool ParseHeights(const std::string& text, std::vector<double>* heights) {
  std::vector<double> v;
  std::string t = text;
  for (char& c : t)
    if (c == ':') c = ',';
  if (!ParseNumberList(t, &v) || v.size() != 3) return false;
  const double a = v[0], b = v[1], step = v[2];
  if (!(a > 0) || !(b >= a) || !(step > 0) || (b - a) / step > 1000) return false;
  heights->clear();
  for (int k = 0; a + k * step <= b + 1e-9 * step; ++k) heights->push_back(a + k * step);
  return true;
}

cv::Scalar Color(const std::string& system) {
  if (system == "stereo") return {200, 100, 30};
  if (system == "vergence") return {30, 130, 240};
  if (system == "monocular") return {60, 160, 60};
  return {150, 50, 150};
}

void Progress(int done, int total, double seconds) {
  const int width = 30, filled = total > 0 ? width * done / total : width;
  std::fprintf(stderr, "\rsweep [%s%s] %d/%d heights, %.0f s", std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), done, total, seconds);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

// "0.82 mm", "4.9 cm", with "(n/N)" when fewer frames than scored were valid; "n/a" for none.
std::string BudgetCell(const SweepRow& r) {
  if (r.n_valid == 0 || !std::isfinite(r.rmse_m)) return "n/a";
  char b[48];
  std::snprintf(b, sizeof b, r.rmse_m < 0.01 ? "%.2f mm" : "%.1f cm", r.rmse_m < 0.01 ? 1000 * r.rmse_m : 100 * r.rmse_m);
  std::string out = b;
  if (r.n_valid < r.n) out += " (" + std::to_string(r.n_valid) + "/" + std::to_string(r.n) + ")";
  return out;
}

// The budget as Markdown (budget.md): per system, RMSE per effect alone and with all at up to
// five of the heights (0.5, 1, 1.75, 3 and 4.5 m when swept, else spread over the sweep), then
// the reported sigma over the RMSE with every effect on, at every height.
std::string BudgetMarkdown(const std::vector<BudgetRow>& rows, const std::vector<double>& heights,
                           const std::vector<HeightSource>& systems, const std::vector<std::string>& effects,
                           int frames) {
  std::vector<double> shown;
  for (double want : {0.5, 1.0, 1.75, 3.0, 4.5})
    for (double h : heights)
      if (std::abs(h - want) < 1e-9) shown.push_back(h);
  if (shown.size() < 3) {
    shown.clear();
    const std::size_t n = heights.size(), k = std::min<std::size_t>(5, n);
    for (std::size_t i = 0; i < k; ++i) shown.push_back(heights[k == 1 ? 0 : i * (n - 1) / (k - 1)]);
  }
  auto find = [&](const std::string& effect, const std::string& system, double h) -> const SweepRow* {
    for (const BudgetRow& b : rows)
      if (b.effect == effect && b.row.system == system && std::abs(b.row.h_true_m - h) < 1e-9) return &b.row;
    return nullptr;
  };
  auto header = [](const std::string& first, const std::vector<double>& hs) {
    std::string line = "| " + first + " |", rule = "| --- |";
    for (double h : hs) {
      char b[32];
      std::snprintf(b, sizeof b, " %g m |", h);
      line += b;
      rule += " ---: |";
    }
    return line + "\n" + rule + "\n";
  };
  std::string md = "RMSE per effect alone (" + std::to_string(frames) +
                   " scored frames per height; (n/N) where fewer were valid)\n";
  for (HeightSource s : systems) {
    const std::string name = HeightSourceName(s);
    md += "\n**" + name + "**\n\n" + header("effect alone", shown);
    for (const std::string& e : effects) {
      md += "| " + e + " |";
      for (double h : shown) {
        const SweepRow* r = find(e, name, h);
        md += " " + (r ? BudgetCell(*r) : std::string("n/a")) + " |";
      }
      md += "\n";
    }
  }
  md += "\n**Reported sigma / RMSE, all effects on** (1.5x either way is issue 18's bound)\n\n" + header("system", heights);
  for (HeightSource s : systems) {
    const std::string name = HeightSourceName(s);
    md += "| " + name + " |";
    for (double h : heights) {
      const SweepRow* r = find("all", name, h);
      char b[32] = "n/a";
      if (r && r->n_valid > 0 && r->rmse_m > 0) std::snprintf(b, sizeof b, "%.2f", r->sigma_reported_m / r->rmse_m);
      md += std::string(" ") + b + " |";
    }
    md += "\n";
  }
  return md;
}

int RunBudgetCommand(const SweepCommandOptions& o, const Config& config, const std::vector<HeightSource>& systems,
                     const std::vector<double>& heights, const std::filesystem::path& dir, int threads);

int RunSweepCommand(const SweepCommandOptions& o) {
  std::vector<HeightSource> systems;
  if (o.system == "all") {
    // The paper had the two rigs only; the monocular and fused estimates are ours (ask for them
    // by name to see them on the paper's hardware).
    if (o.profile == "paper")
      systems = {HeightSource::kStereo, HeightSource::kVergence};
    else
      systems = {HeightSource::kStereo, HeightSource::kVergence, HeightSource::kMonocular, HeightSource::kFused};
  } else {
    for (HeightSource s : {HeightSource::kStereo, HeightSource::kVergence, HeightSource::kMonocular, HeightSource::kFused})
      if (o.system == HeightSourceName(s)) systems = {s};
    if (systems.empty()) return Fail("--system: expected stereo, vergence, monocular, fused or all, got '" + o.system + "'");
  }
  std::vector<double> heights;
  if (!ParseHeights(o.heights, &heights))
    return Fail("--heights: expected A:B:STEP with 0 < A <= B and STEP > 0 (m), got '" + o.heights + "'");
  std::optional<Config> config = LoadConfigOrReport(o.config_path);
  if (!config) return 2;
  if (!o.lighting.empty()) {
    if (o.lighting != "indoor" && o.lighting != "outdoor")
      return Fail("--lighting: expected indoor or outdoor, got '" + o.lighting + "'");
    config->simulation.lighting = o.lighting;
  }
  SweepProfile profile;
  try {
    profile = SweepProfile::Named(o.profile, *config);
  } catch (const std::invalid_argument& e) {
    return Fail(std::string("--") + e.what());
  }
  if (o.budget && o.profile != "realistic")
    return Fail("--budget: expected --profile realistic (the budget is of the realistic rig's effects), got '" +
                o.profile + "'");
  if (o.flights) {
    if (o.profile != "realistic" || o.budget)
      return Fail("--flights: expected --profile realistic without --budget (each flight draws its own calibration "
                  "error), got --profile " + o.profile + (o.budget ? " --budget" : ""));
    if (*o.flights > o.frames.value_or(50))
      return Fail("--flights " + std::to_string(*o.flights) + ": expected at most --frames (" +
                  std::to_string(o.frames.value_or(50)) + "), each flight scores at least one frame");
    profile.flights = *o.flights;
  }
  const std::filesystem::path dir(o.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) return Fail("--out: cannot create the folder " + o.out_dir);
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (o.budget) return RunBudgetCommand(o, *config, systems, heights, dir, threads);
  const int frames = o.frames.value_or(50);

  SweepOptions so;
  so.systems = systems;
  so.frames = frames;
  so.seed = static_cast<std::uint64_t>(o.seed);
  so.camera_rate_hz = config->simulation.camera_rate_hz;
  // Ctrl-C: the heights in progress finish, the rest are left out; sweep.csv and sweep.png then
  // hold the finished ones, whole.
  InterruptScope interrupt;
  so.stop = [] { return InterruptScope::Requested(); };
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  std::vector<SweepRow> rows;
  try {
    Progress(0, static_cast<int>(heights.size()), 0);
    rows = RunSweep(*config, profile, heights, so, threads, [&](int done, int total) { Progress(done, total, elapsed()); });
  } catch (const std::exception& e) {
    return Fail(e.what());
  }

  const std::string csv_path = (dir / "sweep.csv").string();
  AtomicFile csv_file(csv_path);
  interrupt.Track(csv_file);
  std::ostream& csv = csv_file.stream();
  csv << "system,profile,h_true_m,n,n_valid,mean_m,bias_m,rmse_m,std_m,sigma_reported_m\n";
  std::map<std::string, std::vector<const SweepRow*>> by_system;
  for (const SweepRow& r : rows) by_system[r.system].push_back(&r);
  char line[512];
  int no_estimate = 0;
  // A statistic of no valid estimate is "n/a", never 0 (nor nan): n_valid says how many there were.
  auto stat = [](const SweepRow& r, double x) {
    if (r.n_valid == 0 || !std::isfinite(x)) return std::string("n/a");
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", x);
    return std::string(b);
  };
  for (HeightSource s : systems) {
    for (const SweepRow* r : by_system[HeightSourceName(s)]) {
      if (r->n_valid == 0) ++no_estimate;
      std::snprintf(line, sizeof line, "%s,%s,%.6g,%d,%d,", r->system.c_str(), profile.name.c_str(), r->h_true_m, r->n,
                    r->n_valid);
      csv << line << stat(*r, r->mean_m) << "," << stat(*r, r->bias_m) << "," << stat(*r, r->rmse_m) << ","
          << stat(*r, r->std_m) << "," << stat(*r, r->sigma_reported_m) << "\n";
    }
  }

  std::vector<PlotSeries> series;
  for (HeightSource s : systems) {
    const std::string name = HeightSourceName(s);
    PlotSeries rmse, sigma;
    rmse.label = name;
    rmse.color = sigma.color = Color(name);
    rmse.marker = PlotMarker::kCircle;
    sigma.dashed = true;
    sigma.thickness = 1;
    for (const SweepRow* r : by_system[name]) {
      if (r->n_valid == 0 || !std::isfinite(r->rmse_m) || !std::isfinite(r->sigma_reported_m)) continue;
      const double se = r->rmse_m / std::sqrt(2.0 * r->n_valid);  // of an RMSE from n samples
      rmse.x.push_back(r->h_true_m);
      rmse.y.push_back(r->rmse_m);
      rmse.band_lo.push_back(std::max(r->rmse_m - 2 * se, 0.5 * r->rmse_m));
      rmse.band_hi.push_back(r->rmse_m + 2 * se);
      sigma.x.push_back(r->h_true_m);
      sigma.y.push_back(r->sigma_reported_m);
    }
    series.push_back(rmse);
    series.push_back(sigma);
  }
  PlotSeries paper_stereo, paper_humanoid;
  paper_stereo.label = "paper stereo (Fig. 15; 3.5 m outdoor)";
  paper_stereo.x = {1.65, 3.5, 4.5};
  paper_stereo.y = {0.07, 0.41, 0.70};
  paper_humanoid.label = "paper humanoid (1.95 m; 3.9 m outdoor; ~4.5 m)";
  paper_humanoid.x = {1.95, 3.9, 4.5};
  paper_humanoid.y = {0.06, 0.29, 0.40};
  for (PlotSeries* p : {&paper_stereo, &paper_humanoid}) {
    p->line = false;
    p->color = cv::Scalar(30, 30, 30);
  }
  paper_stereo.marker = PlotMarker::kSquare;
  paper_humanoid.marker = PlotMarker::kTriangle;
  series.push_back(paper_stereo);
  series.push_back(paper_humanoid);
  PlotSeries key;
  key.label = "solid: RMSE, band +-2 standard errors";
  PlotSeries key2;
  key2.label = "dashed: reported sigma";
  key2.line = false;
  key.line = false;
  series.push_back(key);
  series.push_back(key2);
  PlotOptions po;
  po.title = "Height error against height (" + profile.name + " profile, " + config->simulation.lighting + ", " +
             std::to_string(frames) + " frames per height)";
  po.x_label = "true height (m)";
  po.y_label = "height error, RMSE (m)";
  po.log_y = true;
  po.x_range = std::make_pair(0.0, std::max(5.0, heights.back() + 0.25));
  po.legend_position = "outside right";
  po.width_px = 1280;
  po.height_px = 640;
  const std::string png_path = (dir / "sweep.png").string();
  try {
    WritePlotPng(png_path, series, po);
  } catch (const std::exception& e) {
    return Fail(e.what());
  }
  csv_file.Commit();
  if (no_estimate > 0)
    std::fprintf(stderr, "sweep: %d of %zu rows had no valid estimate (n/a in sweep.csv)\n", no_estimate, rows.size());
  if (InterruptScope::Requested()) {
    std::fprintf(stderr, "quadsight-cli sweep: interrupted after %zu of %zu heights; wrote them to %s\n",
                 systems.empty() ? 0 : rows.size() / systems.size(), heights.size(), csv_path.c_str());
    return kInterruptedExit;
  }
  std::printf("sweep %s profile: %zu heights x %zu systems, %d frames each, %d threads, %.1f s -> %s, %s\n",
              profile.name.c_str(), heights.size(), systems.size(), frames, threads, elapsed(), csv_path.c_str(),
              png_path.c_str());
  return 0;
}

cv::Scalar EffectColor(std::size_t i) {
  static const cv::Scalar colors[] = {{170, 170, 170}, {40, 40, 200}, {30, 140, 240}, {40, 200, 220}, {60, 170, 60},
                                      {200, 160, 40},  {180, 60, 30}, {160, 60, 160}, {120, 90, 200}, {90, 90, 90}};
  return colors[i % (sizeof colors / sizeof colors[0])];
}

int RunBudgetCommand(const SweepCommandOptions& o, const Config& config, const std::vector<HeightSource>& systems,
                     const std::vector<double>& heights, const std::filesystem::path& dir, int threads) {
  SweepOptions so;
  so.systems = systems;
  so.frames = o.frames.value_or(20);
  so.seed = static_cast<std::uint64_t>(o.seed);
  so.camera_rate_hz = config.simulation.camera_rate_hz;
  InterruptScope interrupt;
  so.stop = [] { return InterruptScope::Requested(); };
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  std::vector<BudgetRow> rows;
  const std::vector<std::string> effects = BudgetEffects();
  try {
    Progress(0, static_cast<int>(heights.size() * effects.size()), 0);
    rows = RunErrorBudget(config, heights, so, threads, [&](int done, int total) { Progress(done, total, elapsed()); });
  } catch (const std::exception& e) {
    return Fail(e.what());
  }
  const std::string csv_path = (dir / "budget.csv").string();
  AtomicFile csv_file(csv_path);
  interrupt.Track(csv_file);
  std::ostream& csv = csv_file.stream();
  csv << "effect,system,h_true_m,n_valid,rmse_m,bias_m,sigma_reported_m\n";
  auto stat = [](const SweepRow& r, double x) {
    if (r.n_valid == 0 || !std::isfinite(x)) return std::string("n/a");
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", x);
    return std::string(b);
  };
  // rmse[effect][system][height index], NaN where there is none.
  std::map<std::string, std::map<std::string, std::vector<double>>> rmse;
  std::map<double, std::size_t> height_index;
  for (std::size_t i = 0; i < heights.size(); ++i) height_index[heights[i]] = i;
  for (const BudgetRow& b : rows) {
    const SweepRow& r = b.row;
    char line[256];
    std::snprintf(line, sizeof line, "%s,%s,%.6g,%d,", b.effect.c_str(), r.system.c_str(), r.h_true_m, r.n_valid);
    csv << line << stat(r, r.rmse_m) << "," << stat(r, r.bias_m) << "," << stat(r, r.sigma_reported_m) << "\n";
    auto& v = rmse[b.effect][r.system];
    v.resize(heights.size(), std::numeric_limits<double>::quiet_NaN());
    if (r.n_valid > 0) v[height_index[r.h_true_m]] = r.rmse_m;
  }
  // One panel per system: at each height, the ideal rig's variance and each effect's excess over
  // it (RMSE_effect^2 - RMSE_ideal^2, 0 when the effect did not raise it), as shares of their
  // sum; above each bar the RMSE with every effect on.
  std::vector<cv::Mat> panels;
  for (HeightSource s : systems) {
    const std::string name = HeightSourceName(s);
    BarChart chart;
    chart.title = name + ": share of the height variance per effect (realistic rig, " + std::to_string(so.frames) +
                  " frames per height); above: RMSE with all effects";
    chart.x_label = "true height (m)";
    chart.y_label = "share of variance (%)";
    chart.width_px = 1280;
    chart.height_px = 400;
    for (double h : heights) {
      char b[16];
      std::snprintf(b, sizeof b, "%g", h);
      chart.categories.push_back(b);
    }
    const std::vector<double>& ideal = rmse["ideal"][name];
    std::vector<double> total(heights.size(), 0.0);
    std::vector<BarLayer> layers;
    for (std::size_t e = 0; e + 1 < effects.size(); ++e) {  // "all" is the note, not a layer
      BarLayer layer;
      layer.label = effects[e];
      layer.color = EffectColor(e);
      const std::vector<double>& v = rmse[effects[e]][name];
      for (std::size_t i = 0; i < heights.size(); ++i) {
        const double r = i < v.size() ? v[i] : std::numeric_limits<double>::quiet_NaN();
        const double r0 = i < ideal.size() ? ideal[i] : std::numeric_limits<double>::quiet_NaN();
        double x = e == 0 ? r * r : r * r - r0 * r0;
        if (!std::isfinite(x) || x < 0) x = 0;
        layer.values.push_back(x);
        total[i] += x;
      }
      layers.push_back(layer);
    }
    for (BarLayer& l : layers)
      for (std::size_t i = 0; i < heights.size(); ++i) l.values[i] = total[i] > 0 ? 100.0 * l.values[i] / total[i] : 0.0;
    chart.layers = layers;
    const std::vector<double>& all = rmse["all"][name];
    for (std::size_t i = 0; i < heights.size(); ++i) {
      char b[32];
      const double r = i < all.size() ? all[i] : std::numeric_limits<double>::quiet_NaN();
      if (std::isfinite(r)) {
        std::snprintf(b, sizeof b, r < 0.01 ? "%.2f mm" : "%.1f cm", r < 0.01 ? 1000 * r : 100 * r);
      } else {
        std::snprintf(b, sizeof b, "n/a");
      }
      chart.notes.push_back(b);
    }
    panels.push_back(RenderStackedBars(chart));
  }
  const std::string png_path = (dir / "budget.png").string();
  try {
    WritePanelsPng(png_path, panels);
  } catch (const std::exception& e) {
    return Fail(e.what());
  }
  const std::string md_path = (dir / "budget.md").string();
  AtomicFile md_file(md_path);
  interrupt.Track(md_file);
  md_file.stream() << BudgetMarkdown(rows, heights, systems, effects, so.frames);
  CommitAll({&csv_file, &md_file});
  if (InterruptScope::Requested()) {
    std::fprintf(stderr, "\nquadsight-cli sweep: interrupted; wrote the finished runs to %s\n", csv_path.c_str());
    return kInterruptedExit;
  }
  std::printf("budget: %zu runs (ideal, %zu effects, all) x %zu heights x %zu systems, %d frames each, %d threads, "
              "%.1f s -> %s, %s, %s\n",
              effects.size(), effects.size() - 2, heights.size(), systems.size(), so.frames, threads, elapsed(),
              csv_path.c_str(), md_path.c_str(), png_path.c_str());
  return 0;
}

}  // namespace

void RegisterSweepCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<SweepCommandOptions>();
  CLI::App* cmd = app.add_subcommand("sweep", "The paper's height sweep (Fig. 15): sweep.csv and sweep.png in --out");
  cmd->add_option("--system", o->system,
                  "stereo, vergence, monocular, fused or all (default; with --profile paper: stereo and vergence)");
  cmd->add_option("--heights", o->heights, "A:B:STEP in m (default 0.5:4.5:0.25)");
  app::AddInteger(cmd, "--frames", &o->frames, NumberRange::Integer(1, 100000),
                  "scored frames per height at the camera rate (default 50; with --budget 20, since the budget "
                  "runs the sweep 10 times); the realistic profile shares them among 10 flights per height");
  app::AddInteger(cmd, "--flights", &o->flights, NumberRange::Integer(1, 10000),
                  "with --profile realistic: flights per height, each with its own draw of the calibration error "
                  "(default 10); more flights pin the RMSE of errors fixed over a flight down (the reported sigma "
                  "against it: with 10 draws an RMSE is known to about 22 %)");
  cmd->add_option("--profile", o->profile,
                  "default (our methods), paper (the paper's hardware and methods, docs/paper_profile.md) or "
                  "realistic (our methods on a rig a user can build: calibration error, unsynchronised "
                  "exposures, rolling shutter, blur, defocus, MJPG, exposure mismatch, flicker; "
                  "docs/error_budget.md)");
  cmd->add_flag("--budget", o->budget,
                "with --profile realistic: the error budget, the sweep once with no effect, once per effect "
                "alone and once with all; writes budget.csv (effect,system,h_true_m,n_valid,rmse_m,bias_m,"
                "sigma_reported_m), budget.md (its tables) and budget.png instead of sweep.csv and sweep.png");
  cmd->add_option("--lighting", o->lighting, "indoor or outdoor (default: the config's)");
  app::AddInteger(cmd, "--seed", &o->seed, NumberRange::Integer(0, std::nullopt),
                  "seed of the hover motion and the sensor noise (default 1)");
  app::AddInteger(cmd, "--threads", &o->threads, NumberRange::Integer(0, 256),
                  "worker threads (default 0: all cores); the numbers do not depend on it");
  cmd->add_option("--config", o->config_path, "configuration (default built-in)");
  cmd->add_option("--out", o->out_dir, "folder for sweep.csv and sweep.png (budget.csv and budget.png)")->required();
  cmd->callback([&action, o] { action = [o] { return RunSweepCommand(*o); }; });
}

}  // namespace qs::cli
