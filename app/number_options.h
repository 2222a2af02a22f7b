// Numeric command-line options for quadsight-cli and the GUI: every number a user types goes
// through core/base/number_option.h (finite, in range, integers that are integers), and a
// refusal is a CLI11 ValidationError, which both mains print as one line and exit 2 on:
//   "--fx: expected a finite number > 0 (px), got 'nan'"
// An option that may be left out is a std::optional (never a 0 or NaN "not given" sentinel);
// one with a default keeps the target's value unless given.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "core/base/number_option.h"

namespace qs::app {

namespace detail {

// The option's long name ("--fx" of "-f,--fx"), which the messages name.
inline std::string OptionName(const std::string& names) {
  const std::size_t comma = names.rfind(',');
  return comma == std::string::npos ? names : names.substr(comma + 1);
}

inline std::string HelpWithRange(const std::string& help, const NumberRange& range) {
  return help + " [" + range.Describe() + "]";
}

template <class Parse>
CLI::Option* AddParsed(CLI::App* app, const std::string& names, const std::string& help, const NumberRange& range,
                       Parse parse) {
  const std::string name = OptionName(names);
  return app->add_option_function<std::string>(
      names,
      [name, range, parse](const std::string& text) {
        try {
          parse(name, text, range);
        } catch (const InputError& e) {
          throw CLI::ValidationError(e.what());
        }
      },
      HelpWithRange(help, range))
      ->type_name(range.integer ? "INT" : "NUMBER");
}

}  // namespace detail

inline CLI::Option* AddNumber(CLI::App* app, const std::string& names, double* target, const NumberRange& range,
                              const std::string& help) {
  return detail::AddParsed(app, names, help, range, [target](const std::string& n, const std::string& t, const NumberRange& r) {
    *target = ParseNumberOption(n, t, r);
  });
}

inline CLI::Option* AddNumber(CLI::App* app, const std::string& names, std::optional<double>* target,
                              const NumberRange& range, const std::string& help) {
  return detail::AddParsed(app, names, help, range, [target](const std::string& n, const std::string& t, const NumberRange& r) {
    *target = ParseNumberOption(n, t, r);
  });
}

template <class Int>
CLI::Option* AddInteger(CLI::App* app, const std::string& names, Int* target, const NumberRange& range,
                        const std::string& help) {
  return detail::AddParsed(app, names, help, range, [target](const std::string& n, const std::string& t, const NumberRange& r) {
    *target = static_cast<Int>(ParseIntegerOption(n, t, r));
  });
}

template <class Int>
CLI::Option* AddInteger(CLI::App* app, const std::string& names, std::optional<Int>* target, const NumberRange& range,
                        const std::string& help) {
  return detail::AddParsed(app, names, help, range, [target](const std::string& n, const std::string& t, const NumberRange& r) {
    *target = static_cast<Int>(ParseIntegerOption(n, t, r));
  });
}

}  // namespace qs::app
