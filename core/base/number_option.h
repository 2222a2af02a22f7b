// Numbers typed by a user on a command line (quadsight-cli, the GUI's options): one strict parser
// for every numeric option, so that no command accepts "nan", "inf", "1e999", "8px" or "2.5" for
// a count, and every refusal reads the same:
//   "--fx: expected a finite number > 0 (px), got 'nan'"
//   "--window: expected an integer from 8 to 4096 (px), got '2.5'"
// Ranges are printed with ShortestDecimal; a one-sided range reads "> 0" or ">= 1", never the
// largest double. A range that the input itself narrows (a window larger than the image) is
// refused by NarrowedRangeError, which says why.
//
// Throws InputError (one line, naming the option). Pure: no CLI11 here (app/number_options.h
// hooks it into CLI11).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/base/input_error.h"

namespace qs {

struct NumberRange {
  std::optional<double> min, max;  // absent: unbounded on that side
  bool min_inclusive = true, max_inclusive = true;
  bool integer = false;  // refuse anything that is not written as a whole number
  std::string unit;      // "px", "m", "s", "rad"; "" for none

  // > 0 (a focal length, a baseline, a duration that must pass).
  static NumberRange Positive(std::string unit);
  // >= 0.
  static NumberRange NonNegative(std::string unit);
  // [lo, hi].
  static NumberRange Between(double lo, double hi, std::string unit);
  // Any finite number.
  static NumberRange Any(std::string unit);
  // Integers in [lo, hi] (hi absent: unbounded above).
  static NumberRange Integer(std::int64_t lo, std::optional<std::int64_t> hi, std::string unit = "");

  bool Contains(double x) const;
  // "a finite number > 0 (px)", "an integer from 8 to 4096 (px)", "an integer >= 0".
  std::string Describe() const;
};

// The text as a finite number within the range, else InputError "<name>: expected ..., got '<text>'".
double ParseNumberOption(const std::string& name, const std::string& text, const NumberRange& range);
std::int64_t ParseIntegerOption(const std::string& name, const std::string& text, const NumberRange& range);

// "--window 8: the image is 1 px wide, smaller than the 8 px minimum": for an option whose
// allowed range is empty because of the input. `value_text` is what the user gave, `why` says
// what narrowed the range.
std::string NarrowedRangeMessage(const std::string& name, const std::string& value_text, const std::string& why);

}  // namespace qs
