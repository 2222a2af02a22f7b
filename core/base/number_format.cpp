#include "core/base/number_format.h"

#include <charconv>
#include <cmath>

namespace qs {

std::string ShortestDecimal(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  // to_chars without a format: the fewest digits that read back as x, in the fixed or the
  // exponent form, whichever is shorter. Never longer than the first of %.1g .. %.17g that reads
  // back (tested), and ten times faster than searching those (the flight logs write every
  // number this way).
  char buf[40];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

}  // namespace qs
