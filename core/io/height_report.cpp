#include "core/io/height_report.h"

#include <nlohmann/json.hpp>

#include "core/base/number_format.h"

namespace qs {
namespace {

std::string Num(double x) { return ShortestDecimal(x); }

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::string LandmarkJson(const std::optional<ImageLandmark>& l) {
  if (!l) return "null";
  return "[" + Num(l->cx_px) + ", " + Num(l->cy_px) + ", " + Num(l->radius_px) + "]";
}

std::string LandmarkCsv(const std::optional<ImageLandmark>& l) {
  if (!l) return ",,";
  return Num(l->cx_px) + "," + Num(l->cy_px) + "," + Num(l->radius_px);
}

}  // namespace

std::string ImageHeightToJson(const ImageHeightResult& r) {
  // Written by hand to keep the field order of the contract and exact numbers; strings through
  // nlohmann for correct escaping.
  std::string s = "{\"system\": " + nlohmann::json(r.system).dump() + ", \"valid\": " + (r.valid ? "true" : "false");
  s += ", \"h_m\": " + (r.valid ? Num(r.h_m) : std::string("null"));
  s += ", \"sigma_m\": " + (r.valid ? Num(r.sigma_m) : std::string("null"));
  s += ", \"disparity_px\": " + (r.disparity_px ? Num(*r.disparity_px) : std::string("null"));
  s += ", \"landmark_left\": " + LandmarkJson(r.landmark_left);
  s += ", \"landmark_right\": " + LandmarkJson(r.landmark_right);
  s += ", \"reason\": " + (r.valid ? std::string("null") : nlohmann::json(r.reason).dump()) + "}";
  return s;
}

std::string ImageHeightCsvHeader() {
  return "left,right,system,valid,h_m,sigma_m,disparity_px,left_cx_px,left_cy_px,left_r_px,right_cx_px,right_cy_px,"
         "right_r_px,reason";
}

std::string ImageHeightToCsvRow(const std::string& left, const std::string& right, const ImageHeightResult& r) {
  std::string s = CsvField(left) + "," + CsvField(right) + "," + r.system + "," + (r.valid ? "1" : "0") + ",";
  s += (r.valid ? Num(r.h_m) : "") + "," + (r.valid ? Num(r.sigma_m) : "") + ",";
  s += (r.disparity_px ? Num(*r.disparity_px) : "") + ",";
  s += LandmarkCsv(r.landmark_left) + "," + LandmarkCsv(r.landmark_right) + ",";
  s += CsvField(r.reason);
  return s;
}

}  // namespace qs
