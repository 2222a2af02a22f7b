// quadsight-cli: the headless command line of quadsight (DESIGN.md, Command-line contract).
// Exit codes: 0 success, 2 bad usage or bad input (one line on stderr), 1 internal error.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "app/cli/command.h"
#include "core/base/input_error.h"
#include "core/io/video_file.h"
#include "app/frame_allocator.h"

int main(int argc, char** argv) {
  qs::app::KeepFrameBuffersInHeap();
  // Our errors are one line each; OpenCV's and FFmpeg's own logs would add more (io/video_file.h).
  qs::QuietVideoLogs();
  CLI::App app{"quadsight-cli: camera-only height estimation, headless"};
  app.set_version_flag("--version", std::string("quadsight-cli ") + QS_VERSION);
  app.require_subcommand(1);
  app.fallthrough(false);

  qs::cli::Action action;
  qs::cli::RegisterConfigCommand(app, action);
  qs::cli::RegisterRenderCommand(app, action);
  qs::cli::RegisterTrackCommand(app, action);
  qs::cli::RegisterShiftCommand(app, action);
  qs::cli::RegisterCalibrateCommand(app, action);
  qs::cli::RegisterDisparityCommand(app, action);
  qs::cli::RegisterHeightCommand(app, action);
  qs::cli::RegisterSweepCommand(app, action);
  qs::cli::RegisterFlyCommand(app, action);
  qs::cli::RegisterSessionCommands(app, action);
  qs::cli::RegisterDevicesCommand(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // With no known command, CLI11 reports a missing subcommand; name the word instead.
    if (app.get_subcommands().empty() && argc > 1 && argv[1][0] != '-') {
      std::cerr << "quadsight-cli: unknown command '" << argv[1] << "' (see quadsight-cli --help)\n";
    } else {
      std::cerr << "quadsight-cli: " << e.what() << " (see quadsight-cli --help)\n";
    }
    return 2;
  }
  if (!action) {
    std::cerr << "quadsight-cli: no command given (see quadsight-cli --help)\n";
    return 2;
  }
  try {
    return action();
  } catch (const qs::InputError& e) {
    // A command that did not catch its own input's error: still the input's fault, exit 2.
    std::cerr << "quadsight-cli: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "quadsight-cli: internal error: " << e.what() << "\n";
    return 1;
  }
}
