// How quadsight-cli subcommands plug into the main: each Register* function adds its CLI11
// subcommand and, when that subcommand is chosen, sets `action` to the work to run after parsing.
// An action returns the exit code: 0 success, 2 bad usage or bad input (one line on stderr).
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "core/io/config.h"

namespace CLI {
class App;
}

namespace qs::cli {

using Action = std::function<int()>;

// The configuration a command runs with: the built-in defaults, or `path` over them. A bad file
// is reported on stderr in one line (file, line, field) and gives nullopt: exit 2.
std::optional<Config> LoadConfigOrReport(const std::string& path);

void RegisterConfigCommand(CLI::App& app, Action& action);
void RegisterRenderCommand(CLI::App& app, Action& action);
void RegisterTrackCommand(CLI::App& app, Action& action);
void RegisterShiftCommand(CLI::App& app, Action& action);
void RegisterCalibrateCommand(CLI::App& app, Action& action);
void RegisterDisparityCommand(CLI::App& app, Action& action);

}  // namespace qs::cli
