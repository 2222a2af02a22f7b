// Benchmark main that prints, after Google Benchmark's table, the speed ratio of each
// "<case>/ours" run against its "<case>/opencv" twin, so every benchmark shows how we compare
// with OpenCV in the same process. Use QS_BENCH_MAIN() instead of BENCHMARK_MAIN().
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>

namespace qs::bench {

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      times_[r.benchmark_name()] = r.GetAdjustedRealTime();
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    bool header = false;
    for (const auto& [name, t_ours] : times_) {
      const auto pos = name.find("/ours");
      if (pos == std::string::npos) continue;
      std::string twin = name;
      twin.replace(pos, 5, "/opencv");
      const auto it = times_.find(twin);
      if (it == times_.end()) continue;
      if (!header) {
        std::printf("\n%-48s %12s\n", "case (ours vs OpenCV, same run)", "speed-up");
        header = true;
      }
      std::printf("%-48s %11.2fx\n", name.substr(0, pos).c_str(), it->second / t_ours);
    }
  }

 private:
  std::map<std::string, double> times_;
};

}  // namespace qs::bench

#define QS_BENCH_MAIN()                                            \
  int main(int argc, char** argv) {                                \
    benchmark::Initialize(&argc, argv);                            \
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1; \
    qs::bench::RatioReporter reporter;                             \
    benchmark::RunSpecifiedBenchmarks(&reporter);                  \
    benchmark::Shutdown();                                         \
    return 0;                                                      \
  }
