#include "app/cli/command.h"

#include <iostream>

namespace qs::cli {

std::optional<Config> LoadConfigOrReport(const std::string& path) {
  if (path.empty()) return Config{};
  try {
    return LoadConfig(path);
  } catch (const ConfigError& e) {
    std::cerr << e.what() << "\n";
    return std::nullopt;
  }
}

}  // namespace qs::cli
