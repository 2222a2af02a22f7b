// How quadsight-cli subcommands plug into the main: each Register* function adds its CLI11
// subcommand and, when that subcommand is chosen, sets `action` to the work to run after parsing.
// An action returns the exit code: 0 success, 2 bad usage or bad input (one line on stderr).
#pragma once

#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config/config.h"

namespace CLI {
class App;
}

namespace qs {
class AtomicFile;
}

namespace qs::cli {

// Where a command writes a table: the file named by an option (an AtomicFile: it replaces an
// earlier file only on Commit(), after a complete run; a failed or interrupted run leaves the
// earlier file as it was), or standard output when no file is named.
class TableOutput {
 public:
  // Throws OutputError "<option> <path>: ..." when the file cannot be written.
  TableOutput(const std::string& option, const std::string& path);
  ~TableOutput();
  std::ostream& stream();
  bool to_file() const { return file_ != nullptr; }
  // Flushes; for a file, renames it over the final name. Throws OutputError.
  void Commit();

 private:
  std::unique_ptr<AtomicFile> file_;
};

using Action = std::function<int()>;

// The configuration a command runs with: the built-in defaults, or `path` over them. A bad file
// is reported on stderr in one line (file, line, field) and gives nullopt: exit 2.
std::optional<Config> LoadConfigOrReport(const std::string& path);

// assets/: $QUADSIGHT_ASSETS, else the source tree's (where the build found it).
std::string AssetsDir();

// --hsv H0,H1,S0,S1,V0,V1 -> thresholds; false with *error naming the option when malformed.
bool ParseHsv(const std::string& text, HsvThresholds* t, std::string* error);
// A comma-separated list of finite numbers ("0.1,-0.2,3"); false when any item is not one.
bool ParseNumberList(const std::string& text, std::vector<double>* values);

void RegisterConfigCommand(CLI::App& app, Action& action);
void RegisterRenderCommand(CLI::App& app, Action& action);
void RegisterTrackCommand(CLI::App& app, Action& action);
void RegisterShiftCommand(CLI::App& app, Action& action);
void RegisterCalibrateCommand(CLI::App& app, Action& action);
void RegisterDisparityCommand(CLI::App& app, Action& action);
void RegisterHeightCommand(CLI::App& app, Action& action);
void RegisterSweepCommand(CLI::App& app, Action& action);
void RegisterFlyCommand(CLI::App& app, Action& action);
// record, replay, info, export
void RegisterSessionCommands(CLI::App& app, Action& action);
// devices
void RegisterDevicesCommand(CLI::App& app, Action& action);

}  // namespace qs::cli
