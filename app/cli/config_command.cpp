// `quadsight-cli config check FILE` and `quadsight-cli config dump [--config FILE]`.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>

#include "app/cli/command.h"
#include "core/config/config.h"
#include "core/sim/faults.h"
#include "core/sim/realism.h"

namespace qs::cli {

void RegisterConfigCommand(CLI::App& app, Action& action) {
  CLI::App* config = app.add_subcommand("config", "Validate a configuration file or print the defaults");
  config->require_subcommand(1);

  auto check_path = std::make_shared<std::string>();
  CLI::App* check = config->add_subcommand(
      "check", "Validate FILE; exits 0 when it loads, 2 with one line naming the file, line and field");
  check->add_option("FILE", *check_path, "YAML configuration file")->required();
  check->callback([&action, check_path] {
    action = [check_path] {
      try {
        const Config c = LoadConfig(*check_path);
        CheckConfigFaults(c, *check_path);
        CheckConfigRealism(c, *check_path);
      } catch (const ConfigError& e) {
        std::cerr << e.what() << "\n";
        return 2;
      }
      std::cout << *check_path << ": ok\n";
      return 0;
    };
  });

  auto dump_path = std::make_shared<std::string>();
  CLI::App* dump = config->add_subcommand(
      "dump", "Print the effective configuration as YAML: the defaults, or FILE merged over them");
  dump->add_option("--config", *dump_path, "YAML file whose values override the defaults");
  dump->callback([&action, dump_path] {
    action = [dump_path] {
      try {
        const Config c = dump_path->empty() ? Config{} : LoadConfig(*dump_path);
        std::cout << ConfigToYaml(c);
      } catch (const ConfigError& e) {
        std::cerr << e.what() << "\n";
        return 2;
      }
      return 0;
    };
  });
}

}  // namespace qs::cli
