#include "core/io/image_list.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "core/base/file_read.h"
#include "core/base/input_error.h"
#include "core/base/strict_number.h"
#include "core/io/pair_files.h"

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string Shown(const std::string& s) {
  std::string out;
  for (char c : s.substr(0, 60)) {
    const unsigned char u = static_cast<unsigned char>(c);
    out += (u < 0x20 || u == 0x7f) ? '?' : c;
  }
  return "'" + out + (s.size() > 60 ? "...'" : "'");
}

}  // namespace

ImageList ParseImageList(const std::string& text, const std::string& source) {
  auto fail = [&](int line, const std::string& column, const std::string& what) {
    std::string s = source + ":" + std::to_string(line) + ": ";
    if (!column.empty()) s += column + ": ";
    throw InputError(s + what);
  };
  static const char* const kColumns[] = {"left", "right", "a1", "a2", "a3", "a4"};
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  std::vector<int> column_of(6, -1);  // kColumns index -> field index
  std::size_t fields = 0;
  bool have_header = false;
  ImageList list;
  while (std::getline(in, raw)) {
    ++line;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    for (char c : raw) {
      const unsigned char u = static_cast<unsigned char>(c);
      if ((u < 0x20 && c != '\t') || u == 0x7f) {
        fail(line, "", "expected text, got a control character (byte " + std::to_string(u) + ")");
      }
    }
    if (raw.find_first_not_of(" \t") == std::string::npos) continue;
    const std::vector<std::string> f = SplitCsvLine(raw);
    if (!have_header) {
      for (std::size_t i = 0; i < f.size(); ++i) {
        const auto it = std::find(std::begin(kColumns), std::end(kColumns), f[i]);
        if (it == std::end(kColumns)) {
          fail(line, "", "expected a header of columns left,right[,a1,a2,a3[,a4]], got the column " +
                             Shown(f[i]));
        }
        const auto k = static_cast<std::size_t>(it - std::begin(kColumns));
        if (column_of[k] >= 0) fail(line, f[i], "expected each column once, got it twice");
        column_of[k] = static_cast<int>(i);
      }
      if (column_of[0] < 0 || column_of[1] < 0) {
        fail(line, "", "expected a header with columns left,right[,a1,a2,a3[,a4]], got " + Shown(raw));
      }
      const int angle_columns = (column_of[2] >= 0) + (column_of[3] >= 0) + (column_of[4] >= 0);
      if (angle_columns != 0 && angle_columns != 3) {
        fail(line, "", "expected all of a1,a2,a3 (joint angles, rad) or none, got " + Shown(raw));
      }
      if (column_of[5] >= 0 && angle_columns == 0) fail(line, "a4", "expected a1,a2,a3 with a4");
      list.has_angles = angle_columns == 3;
      fields = f.size();
      have_header = true;
      continue;
    }
    // SplitCsvLine drops one trailing empty field ("a,b," -> 2 fields): count the commas.
    const std::size_t commas = static_cast<std::size_t>(std::count(raw.begin(), raw.end(), ','));
    const bool empty_a4_at_end = column_of[5] == static_cast<int>(fields) - 1 && commas + 2 == fields;
    if (commas + 1 != fields && !empty_a4_at_end) {
      fail(line, "", "expected " + std::to_string(fields) + " fields as in the header, got " +
                         std::to_string(commas + 1));
    }
    if (list.rows.size() >= kMaxImageListRows) {
      fail(line, "", "expected at most " + std::to_string(kMaxImageListRows) + " rows");
    }
    auto field = [&](int k) {
      const int c = column_of[static_cast<std::size_t>(k)];
      return c >= 0 && c < static_cast<int>(f.size()) ? f[static_cast<std::size_t>(c)] : std::string();
    };
    ImageListRow row;
    row.line = line;
    row.left = field(0);
    row.right = field(1);
    if (row.left.empty()) fail(line, "left", "expected the path of the left image, got nothing");
    if (row.right.empty()) fail(line, "right", "expected the path of the right image, got nothing");
    if (list.has_angles) {
      for (int k = 2; k <= 5; ++k) {
        const std::string t = field(k);
        if (k == 5 && t.empty()) break;
        const std::optional<double> a = ParseStrictDecimal(t);
        if (!a || std::abs(*a) > kPi) {
          fail(line, kColumns[k],
               std::string("expected a joint angle in rad in [-pi, pi], written as ") + kDecimalGrammar +
                   ", got " + Shown(t));
        }
        row.angles_rad.push_back(*a);
      }
    }
    list.rows.push_back(std::move(row));
  }
  if (!have_header) {
    throw InputError(source + ": expected a header line left,right[,a1,a2,a3[,a4]], got an empty list");
  }
  if (list.rows.empty()) {
    throw InputError(source + ": expected at least one row of images after the header, got none");
  }
  return list;
}

ImageList ReadImageList(const std::string& path) {
  return ParseImageList(ReadInputFile(path, kMaxTextFileBytes, "image list"), path);
}

}  // namespace qs
