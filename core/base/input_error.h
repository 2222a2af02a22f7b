// The one base of every "the input is at fault" error (DESIGN.md, Command-line contract): a
// config, calibration, image, PFM, Middlebury, session or list file that cannot be used, or an
// option out of its range. what() is one line naming the file or option and what was expected;
// the CLI prints it and exits 2, the GUI shows it. Anything else that escapes is an internal
// error (exit 1).
#pragma once

#include <stdexcept>
#include <string>

namespace qs {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace qs
