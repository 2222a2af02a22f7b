// The machine-readable forms of an ImageHeightResult (quadsight-cli height): one JSON object, or
// one CSV row under a fixed header. Numbers are written as the shortest decimal that reads back
// exactly (number_format.h), so a reader gets the estimator's double bit for bit; absent values
// are JSON null and empty CSV fields; booleans in CSV are 1/0.
//
// JSON: {"system", "valid", "h_m", "sigma_m", "disparity_px", "landmark_left": [cx, cy, r],
//        "landmark_right": [cx, cy, r], "reason"} (reason null when valid).
// CSV:  left,right,system,valid,h_m,sigma_m,disparity_px,left_cx_px,left_cy_px,left_r_px,
//       right_cx_px,right_cy_px,right_r_px,reason (the reason quoted when it holds , or ").
#pragma once

#include <string>

#include "core/io/image_height.h"

namespace qs {

std::string ImageHeightToJson(const ImageHeightResult& r);  // one line, no trailing newline
std::string ImageHeightCsvHeader();                          // no trailing newline
std::string ImageHeightToCsvRow(const std::string& left, const std::string& right, const ImageHeightResult& r);

}  // namespace qs
