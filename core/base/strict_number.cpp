#include "core/base/strict_number.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace qs {
namespace {

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// Length of the integer part [+-]?(0|[1-9][0-9]*) at the start of s, or 0 when there is none.
std::size_t IntegerPart(const std::string& s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  if (i >= s.size() || !IsDigit(s[i])) return 0;
  if (s[i] == '0') return i + 1;
  while (i < s.size() && IsDigit(s[i])) ++i;
  return i;
}

}  // namespace

std::optional<double> ParseStrictDecimal(const std::string& text) {
  std::size_t i = IntegerPart(text);
  if (i == 0) return std::nullopt;
  if (i < text.size() && text[i] == '.') {
    ++i;
    const std::size_t start = i;
    while (i < text.size() && IsDigit(text[i])) ++i;
    if (i == start) return std::nullopt;
  }
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
    const std::size_t start = i;
    while (i < text.size() && IsDigit(text[i])) ++i;
    if (i == start) return std::nullopt;
  }
  if (i != text.size()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

std::optional<std::int64_t> ParseStrictInteger(const std::string& text) {
  const std::size_t n = IntegerPart(text);
  if (n == 0 || n != text.size()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long long x = std::strtoll(text.c_str(), &end, 10);
  if (errno == ERANGE || end != text.c_str() + text.size()) return std::nullopt;
  return static_cast<std::int64_t>(x);
}

}  // namespace qs
