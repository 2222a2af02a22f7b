// ConfigPanel: shows the configuration tree and edits a copy of it. Nothing running is touched:
// Draw() returns true when the operator pressed Apply on a copy that validates, and the owner
// hands applied() to the pipeline between frames (STYLE.md: a slider never writes into a running
// estimator). The fields and their ranges come from the config structs' Fields() descriptions.
#pragma once

#include <string>

#include "core/config/config.h"

namespace qs::ui {

class ConfigPanel {
 public:
  ConfigPanel(Config config, std::string path);

  // Draws the panel contents into the current ImGui window. Returns true on a valid Apply.
  bool Draw();

  const Config& applied() const { return applied_; }
  // Another panel applied `config` (HSV thresholds, scenario): take it as the applied config and
  // carry those sections into the edited copy too, keeping the operator's other edits.
  void SetApplied(const Config& config);

 private:
  Config applied_;
  Config edited_;
  std::string path_;     // where Save writes; "" when the defaults are in use
  std::string message_;  // result of the last Apply, Save or Load
  bool message_is_error_ = false;
  bool dirty_ = false;  // edited_ differs from applied_
};

}  // namespace qs::ui
