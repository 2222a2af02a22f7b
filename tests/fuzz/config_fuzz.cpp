// Fuzz target: the config loader (core/config/config.h, strict YAML of core/config/yaml_strict.h).
// Any text either parses or throws ConfigError, one line; what parses writes back (ConfigToYaml)
// to text that parses to the same config again. Any other exception escaping is a crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/config/config.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const qs::Config config = qs::ParseConfig(text, "fuzz.yml");
    const qs::Config again = qs::ParseConfig(qs::ConfigToYaml(config), "dump.yml");
    QS_FUZZ_CHECK(again == config);
  } catch (const qs::ConfigError& e) {
    const std::string what = e.what();
    QS_FUZZ_CHECK(!what.empty() && what.find('\n') == std::string::npos);
  }
  return 0;
}
