// How quadsight-cli subcommands plug into the main: each Register* function adds its CLI11
// subcommand and, when that subcommand is chosen, sets `action` to the work to run after parsing.
// An action returns the exit code: 0 success, 2 bad usage or bad input (one line on stderr).
#pragma once

#include <functional>

namespace CLI {
class App;
}

namespace qs::cli {

using Action = std::function<int()>;

void RegisterConfigCommand(CLI::App& app, Action& action);
void RegisterRenderCommand(CLI::App& app, Action& action);
void RegisterTrackCommand(CLI::App& app, Action& action);

}  // namespace qs::cli
