#include "core/pipeline/source_registry.h"

#include <stdexcept>

namespace qs {

SourceSpec SourceSpec::Parse(const std::string& text, RigKind rig) {
  SourceSpec s;
  s.rig = rig;
  const std::size_t colon = text.find(':');
  s.kind = text.substr(0, colon);
  if (colon != std::string::npos) s.argument = text.substr(colon + 1);
  if (s.kind.empty()) throw std::invalid_argument("source: expected a kind such as 'sim', got '" + text + "'");
  return s;
}

std::string SourceSpec::ToString() const { return argument.empty() ? kind : kind + ":" + argument; }

void SourceRegistry::Register(const std::string& kind, SourceFactory factory) { factories_[kind] = std::move(factory); }

std::vector<std::string> SourceRegistry::kinds() const {
  std::vector<std::string> out;
  for (const auto& [kind, factory] : factories_) out.push_back(kind);
  return out;
}

std::unique_ptr<FrameSource> SourceRegistry::Make(const SourceSpec& spec, const Config& config) const {
  const auto it = factories_.find(spec.kind);
  if (it == factories_.end()) {
    std::string known;
    for (const std::string& k : kinds()) known += (known.empty() ? "" : ", ") + k;
    throw std::invalid_argument("source: unknown kind '" + spec.kind + "' (known: " + (known.empty() ? "none" : known) + ")");
  }
  std::unique_ptr<FrameSource> source = it->second(spec, config);
  if (!source) throw std::invalid_argument("source '" + spec.ToString() + "': the factory made nothing");
  return source;
}

}  // namespace qs
