// Speed of a whole `quadsight-cli fly --scenario hover --duration 20` process, start-up and
// figures included (the target: whole process >= 10 x real time). It runs the real CLI as a child
// process twice: with a cold floor texture cache (QS_CACHE_DIR a fresh empty folder, so the
// 2048 x 2048 floor is generated and written, core/sim/scene.h) and then warm (the same folder, so
// the floor is read). For each: the process's wall clock and real-time factor (20 s / wall), its
// CPU time (user + system, both threads), the flight loop alone from the CLI's summary.json
// (wall_s, real_time_factor, cpu_s), and the rest, outside the loop: start-up (loading, the
// scene, the World) and the CSVs and figures written after it. A simulator has no OpenCV
// equivalent, so no OpenCV ratio is printed. Wall clocks on a shared machine vary with the load,
// which is printed beside them.
//
// Usage: fly_process_bench [WARM_RUNS]   (default 1; the best warm run is judged)
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

extern char** environ;

namespace {

namespace fs = std::filesystem;

constexpr double kTargetRtf = 10.0;
constexpr double kDurationS = 20.0;

struct Run {
  bool ok = false;
  double wall_s = 0, cpu_s = 0;            // the whole process
  double loop_wall_s = 0, loop_cpu_s = 0;  // the flight loop, from summary.json
  double loop_rtf = 0;
};

// Runs quadsight-cli fly with QS_CACHE_DIR=cache_dir, its output in out_dir (stdout and stderr in
// out_dir/cli.log), and times it.
Run FlyProcess(const fs::path& cache_dir, const fs::path& out_dir) {
  Run r;
  fs::create_directories(out_dir);
  const std::string log = (out_dir / "cli.log").string();
  const std::string duration = std::to_string(static_cast<int>(kDurationS));
  std::vector<std::string> args = {QS_CLI_PATH,  "fly",    "--scenario", "hover",
                                   "--duration", duration, "--out",      out_dir.string()};
  std::vector<std::string> env = {"QS_CACHE_DIR=" + cache_dir.string()};
  for (char** e = environ; *e; ++e) {
    if (std::strncmp(*e, "QS_CACHE_DIR=", 13) != 0) env.emplace_back(*e);
  }
  auto pointers = [](std::vector<std::string>& v) {
    std::vector<char*> p;
    for (std::string& s : v) p.push_back(s.data());
    p.push_back(nullptr);
    return p;
  };
  std::vector<char*> argv = pointers(args), envp = pointers(env);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);

  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    std::fprintf(stderr, "fly_process_bench: cannot start %s: %s\n", argv[0],
                 std::strerror(spawned));
    return r;
  }
  int status = 0;
  rusage usage{};
  if (wait4(pid, &status, 0, &usage) != pid) return r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto seconds = [](const timeval& tv) {
    return static_cast<double>(tv.tv_sec) + 1e-6 * static_cast<double>(tv.tv_usec);
  };
  r.cpu_s = seconds(usage.ru_utime) + seconds(usage.ru_stime);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "fly_process_bench: quadsight-cli fly failed (see %s)\n", log.c_str());
    return r;
  }
  try {
    std::ifstream in(out_dir / "summary.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    r.loop_wall_s = j.at("wall_s").get<double>();
    r.loop_rtf = j.at("real_time_factor").get<double>();
    r.loop_cpu_s = j.at("cpu_s").get<double>();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fly_process_bench: cannot read %s: %s\n",
                 (out_dir / "summary.json").c_str(), e.what());
    return r;
  }
  r.ok = true;
  return r;
}

void Print(const char* name, const Run& r) {
  double load[1] = {0};
  getloadavg(load, 1);
  std::printf("%-6s %9.2f %8.1f %9.2f | %9.2f %8.1f %9.2f | %9.2f %9.2f | %6.1f\n", name, r.wall_s,
              kDurationS / r.wall_s, r.cpu_s, r.loop_wall_s, r.loop_rtf, r.loop_cpu_s,
              r.wall_s - r.loop_wall_s, r.cpu_s - r.loop_cpu_s, load[0]);
}

}  // namespace

int main(int argc, char** argv) {
  const int warm_runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 1;
  std::string tmp = (fs::temp_directory_path() / "qs_fly_process_bench_XXXXXX").string();
  if (!mkdtemp(tmp.data())) {
    std::perror("fly_process_bench: mkdtemp");
    return 1;
  }
  const fs::path root(tmp), cache = root / "cache";
  struct RemoveOnExit {
    fs::path path;
    ~RemoveOnExit() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  } remove_root{root};
  fs::create_directories(cache);  // fresh and empty: the first run is cold

  std::printf(
      "fly_process_bench: the whole process `quadsight-cli fly --scenario hover --duration %.0f`, "
      "as a child\n",
      kDurationS);
  std::printf(
      "real-time factor = %.0f simulated s / wall-clock s; cpu = user + system s of the process "
      "(both threads)\n",
      kDurationS);
  std::printf(
      "loop: the flight loop alone (the CLI's summary.json); outside: start-up, and the CSVs and "
      "figures after\n");
  std::printf(
      "(no OpenCV equivalent exists for a simulated flight, so no OpenCV ratio is printed)\n");
  std::printf("%ld CPUs online; load: the 1-minute load average after each run\n\n",
              sysconf(_SC_NPROCESSORS_ONLN));
  std::printf("%-6s %9s %8s %9s | %9s %8s %9s | %9s %9s | %6s\n", "cache", "wall s", "RTF", "cpu s",
              "loop wall", "loop RTF", "loop cpu", "outside", "out cpu", "load");

  const Run cold = FlyProcess(cache, root / "out-cold");
  if (!cold.ok) return 1;
  Print("cold", cold);
  std::size_t files = 0;
  std::uintmax_t bytes = 0;
  for (const auto& e : fs::directory_iterator(cache)) {
    ++files;
    bytes += e.file_size();
  }
  Run best;
  for (int i = 0; i < warm_runs; ++i) {
    const Run warm = FlyProcess(cache, root / ("out-warm" + std::to_string(i)));
    if (!warm.ok) return 1;
    Print("warm", warm);
    if (warm.wall_s < best.wall_s || !best.ok) best = warm;
  }
  std::printf(
      "\ncache after the cold run: %zu file(s), %.1f MB; wall outside the loop, cold minus warm: "
      "%.2f s\n",
      files, static_cast<double>(bytes) / 1e6,
      (cold.wall_s - cold.loop_wall_s) - (best.wall_s - best.loop_wall_s));
  const double rtf = kDurationS / best.wall_s;
  std::printf("target: whole-process real-time factor >= %.0f: %s (warm, %.1f)\n", kTargetRtf,
              rtf >= kTargetRtf ? "PASS" : "FAIL", rtf);
  return 0;
}
