#include "core/base/number_option.h"

#include "core/base/strict_number.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>

#include "core/base/number_format.h"

namespace qs {

NumberRange NumberRange::Positive(std::string unit) {
  NumberRange r;
  r.min = 0.0;
  r.min_inclusive = false;
  r.unit = std::move(unit);
  return r;
}

NumberRange NumberRange::NonNegative(std::string unit) {
  NumberRange r;
  r.min = 0.0;
  r.unit = std::move(unit);
  return r;
}

NumberRange NumberRange::Between(double lo, double hi, std::string unit) {
  NumberRange r;
  r.min = lo;
  r.max = hi;
  r.unit = std::move(unit);
  return r;
}

NumberRange NumberRange::Any(std::string unit) {
  NumberRange r;
  r.unit = std::move(unit);
  return r;
}

NumberRange NumberRange::Integer(std::int64_t lo, std::optional<std::int64_t> hi, std::string unit) {
  NumberRange r;
  r.integer = true;
  r.min = static_cast<double>(lo);
  if (hi) r.max = static_cast<double>(*hi);
  r.unit = std::move(unit);
  return r;
}

bool NumberRange::Contains(double x) const {
  if (!std::isfinite(x)) return false;
  if (integer && x != std::floor(x)) return false;
  if (min && (min_inclusive ? x < *min : x <= *min)) return false;
  if (max && (max_inclusive ? x > *max : x >= *max)) return false;
  return true;
}

std::string NumberRange::Describe() const {
  // Integers as integers ("100000", not "1e+05"); other bounds as the shortest decimal.
  auto num = [this](double x) {
    return integer && std::abs(x) < 9e15 ? std::to_string(static_cast<long long>(x)) : ShortestDecimal(x);
  };
  std::string s = integer ? "an integer" : "a finite number";
  if (min && max) {
    if (min_inclusive && max_inclusive) {
      s += " from " + num(*min) + " to " + num(*max);
    } else {
      s += std::string(min_inclusive ? " >= " : " > ") + num(*min) + " and" +
           (max_inclusive ? " <= " : " < ") + num(*max);
    }
  } else if (min) {
    s += std::string(min_inclusive ? " >= " : " > ") + num(*min);
  } else if (max) {
    s += std::string(max_inclusive ? " <= " : " < ") + num(*max);
  }
  if (!unit.empty()) s += " (" + unit + ")";
  return s;
}

namespace {

[[noreturn]] void Refuse(const std::string& name, const std::string& text, const NumberRange& range) {
  throw InputError(name + ": expected " + range.Describe() + ", got '" + text + "'");
}

}  // namespace

double ParseNumberOption(const std::string& name, const std::string& text, const NumberRange& range) {
  if (range.integer) return static_cast<double>(ParseIntegerOption(name, text, range));
  // The one decimal grammar of every file we read (core/base/strict_number.h): no hex, no
  // inf/nan words, no leading zeros, nothing around the number; finite only.
  const std::optional<double> x = ParseStrictDecimal(text);
  if (!x || !range.Contains(*x)) Refuse(name, text, range);
  return *x;
}

std::int64_t ParseIntegerOption(const std::string& name, const std::string& text, const NumberRange& range) {
  const std::optional<std::int64_t> v = ParseStrictInteger(text);
  if (!v) Refuse(name, text, range);
  NumberRange as_integer = range;
  as_integer.integer = true;
  if (!as_integer.Contains(static_cast<double>(*v))) Refuse(name, text, as_integer);
  return *v;
}

std::string NarrowedRangeMessage(const std::string& name, const std::string& value_text, const std::string& why) {
  return name + " " + value_text + ": " + why;
}

}  // namespace qs
