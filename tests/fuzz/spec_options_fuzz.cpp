// Fuzz target: the one grammar of a live source's argument (core/hw/spec_options.h). Any text
// either parses or throws std::invalid_argument naming the source kind; what parses prints back
// (ToString) to text that parses to the same again; the typed getters return in-range, finite
// values or throw std::invalid_argument, never anything else.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "core/hw/spec_options.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

bool StartsWith(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

// Each getter on a key that the argument may hold; only std::invalid_argument may come out.
void ExerciseGetters(const qs::SpecOptions& o) {
  for (const char* key : {"fps", "size", "calib", "fourcc", "hid", "cameras", "times", "a", "x"}) {
    try {
      const double v = o.Number(key, 1.5, -10.0, 1000.0);
      QS_FUZZ_CHECK(std::isfinite(v) && v >= -10.0 && v <= 1000.0);
    } catch (const std::invalid_argument& e) {
      QS_FUZZ_CHECK(StartsWith(e.what(), "source 'cameras': option "));
    }
    try {
      const int v = o.Integer(key, 7, -3, 120);
      QS_FUZZ_CHECK(v >= -3 && v <= 120);
    } catch (const std::invalid_argument& e) {
      QS_FUZZ_CHECK(StartsWith(e.what(), "source 'cameras': option "));
    }
    try {
      int w = 0, h = 0;
      if (o.Size(key, &w, &h)) QS_FUZZ_CHECK(w >= 1 && w <= 16384 && h >= 1 && h <= 16384);
      else QS_FUZZ_CHECK(!o.has(key));
    } catch (const std::invalid_argument& e) {
      QS_FUZZ_CHECK(StartsWith(e.what(), "source 'cameras': option "));
    }
    QS_FUZZ_CHECK(o.has(key) || o.Text(key, "fallback") == "fallback");
  }
  try {
    o.RejectUnknown({"calib", "size", "fps", "fourcc"});
  } catch (const std::invalid_argument& e) {
    QS_FUZZ_CHECK(StartsWith(e.what(), "source 'cameras': unknown option '"));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string argument(reinterpret_cast<const char*>(data), size);
  qs::SpecOptions parsed;
  try {
    parsed = qs::SpecOptions::Parse("cameras", argument);
  } catch (const std::invalid_argument& e) {
    QS_FUZZ_CHECK(StartsWith(e.what(), "source 'cameras': "));
    return 0;
  }
  const std::string text = parsed.ToString();
  qs::SpecOptions again;
  try {
    again = qs::SpecOptions::Parse("cameras", text);
  } catch (const std::invalid_argument&) {
    QS_FUZZ_CHECK(!"ToString gave text that does not parse");
  }
  QS_FUZZ_CHECK(again.items() == parsed.items());
  QS_FUZZ_CHECK(again.ToString() == text);
  for (const std::string& item : parsed.items()) {
    QS_FUZZ_CHECK(!item.empty());
    QS_FUZZ_CHECK(item.find_first_of(",;") == std::string::npos);
  }
  ExerciseGetters(parsed);
  return 0;
}
