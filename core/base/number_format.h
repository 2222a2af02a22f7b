// Number formatting shared by the config writer and the error messages of the loaders.
#pragma once

#include <string>

namespace qs {

// The shortest decimal that reads back as exactly x (std::to_chars: fixed or exponent form,
// whichever is shorter, e.g. "100", "0.1", "1e-05", "1.5e+20"); "nan", "inf", "-inf" for the
// non-finite values.
std::string ShortestDecimal(double x);

}  // namespace qs
