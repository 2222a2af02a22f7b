// One decimal grammar for every number a text file gives (configs, calibrations, PFM headers,
// Middlebury calib.txt, image lists), so that "0640" is never octal 416, "0x10" never 16, and
// ".inf", "nan" or "1_000" never a number.
//
//   decimal: [+-]? (0 | [1-9][0-9]*) ( . [0-9]+ )? ( [eE] [+-]? [0-9]+ )?     finite only
//   integer: [+-]? (0 | [1-9][0-9]*)                                          fits in int64
//
// The functions return nullopt for text outside the grammar or out of range (a decimal that
// overflows to infinity, an integer past int64); they never throw. kDecimalGrammar and
// kIntegerGrammar are the words an error message uses for "what was expected".
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace qs {

inline constexpr const char* kDecimalGrammar =
    "a decimal number such as 640, -0.25 or 1.5e-3 (no leading zeros, hex, inf or nan)";
inline constexpr const char* kIntegerGrammar =
    "a decimal integer such as 640 (no leading zeros, hex or fraction)";

std::optional<double> ParseStrictDecimal(const std::string& text);
std::optional<std::int64_t> ParseStrictInteger(const std::string& text);

}  // namespace qs
