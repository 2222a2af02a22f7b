#include "app/cli/command.h"

#include "core/sim/faults.h"
#include "core/sim/realism.h"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "core/base/atomic_file.h"

namespace qs::cli {

std::optional<Config> LoadConfigOrReport(const std::string& path) {
  if (path.empty()) return Config{};
  try {
    Config c = LoadConfig(path);
    CheckConfigFaults(c, path);
    CheckConfigRealism(c, path);
    return c;
  } catch (const ConfigError& e) {
    std::cerr << e.what() << "\n";
    return std::nullopt;
  }
}

TableOutput::TableOutput(const std::string& option, const std::string& path) {
  if (path.empty()) return;
  try {
    file_ = std::make_unique<AtomicFile>(path);
  } catch (const OutputError& e) {
    throw OutputError(option + ": " + e.what());
  }
}

TableOutput::~TableOutput() = default;

std::ostream& TableOutput::stream() { return file_ ? file_->stream() : std::cout; }

void TableOutput::Commit() {
  if (file_) {
    file_->Commit();
  } else {
    std::cout.flush();
    if (!std::cout) throw OutputError("standard output: write failed");
  }
}

std::string AssetsDir() {
  if (const char* env = std::getenv("QUADSIGHT_ASSETS")) return env;
  return QS_ASSETS_DIR;
}

bool ParseHsv(const std::string& text, HsvThresholds* t, std::string* error) {
  std::vector<double> v;
  const std::string expected = "--hsv: expected six integers H0,H1,S0,S1,V0,V1, got '" + text + "'";
  if (!ParseNumberList(text, &v) || v.size() != 6) {
    *error = expected;
    return false;
  }
  for (double x : v) {
    if (x != std::floor(x) || std::abs(x) > 1e6) {
      *error = expected;
      return false;
    }
  }
  auto i = [&](int k) { return static_cast<int>(v[static_cast<std::size_t>(k)]); };
  *t = HsvThresholds{i(0), i(1), i(2), i(3), i(4), i(5)};
  try {
    t->Validate("--hsv ");
  } catch (const std::invalid_argument& e) {
    *error = e.what();
    return false;
  }
  return true;
}

bool ParseNumberList(const std::string& text, std::vector<double>* values) {
  values->clear();
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double x = std::stod(item, &used);
      while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
      if (used != item.size() || !std::isfinite(x)) return false;
      values->push_back(x);
    } catch (const std::exception&) {
      return false;
    }
  }
  return !values->empty() && (text.empty() || text.back() != ',');
}

}  // namespace qs::cli
