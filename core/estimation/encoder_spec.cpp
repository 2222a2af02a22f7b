#include "core/estimation/encoder_spec.h"

#include <cmath>
#include <stdexcept>

namespace qs {
namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

EncoderSpec EncoderSpec::Profile(const std::string& name) {
  EncoderSpec e;
  if (name == "14bit") {
    e.step_rad = 2.0 * kPi / 16384.0;
  } else if (name == "ax12") {
    e.step_rad = 300.0 * kPi / 180.0 / 1024.0;
    e.backlash_rad = 0.3 * kPi / 180.0;
  } else if (name != "ideal") {
    throw std::invalid_argument("unknown servo profile \"" + name + "\": expected one of 14bit, ax12, ideal");
  }
  return e;
}

void EncoderSpec::Validate() const {
  if (!(std::isfinite(step_rad) && step_rad >= 0)) throw std::invalid_argument("encoder.step_rad: expected a step >= 0 rad");
  if (!(std::isfinite(backlash_rad) && backlash_rad >= 0))
    throw std::invalid_argument("encoder.backlash_rad: expected a width >= 0 rad");
  if (!(std::isfinite(offset_sigma_rad) && offset_sigma_rad >= 0))
    throw std::invalid_argument("encoder.offset_sigma_rad: expected a sigma >= 0 rad");
}

}  // namespace qs
