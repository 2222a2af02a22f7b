// Number formatting shared by the config writer and the error messages of the loaders.
#pragma once

#include <string>

namespace qs {

// The shortest decimal (%g, 1 to 17 digits) that reads back as exactly x; "nan", "inf", "-inf"
// for the non-finite values.
std::string ShortestDecimal(double x);

}  // namespace qs
