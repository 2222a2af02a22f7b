// The image list of `height --list`: a CSV file, one pair of images a row.
//
//   left,right[,a1,a2,a3[,a4]]        header: these column names, each once, in any order
//   imgs/l01.png,imgs/r01.png,0.1,0.1,0.05
//
// Paths are as written (relative ones are the caller's to resolve against the list's folder);
// a1..a4 are head joint angles in rad (height_command.cpp: pans of heads 1 and 2, tilt of
// head 2, optionally tilt of head 1), decimals of the one grammar (base/strict_number.h) with
// |a| <= pi; a4 may be left empty. Blank lines are skipped; a trailing CR is dropped. Every row
// has exactly the header's number of fields (no quoting: paths with commas are not supported).
//
// ParseImageList throws InputError "<source>:<line>: <column>: expected ..., got ..." for the
// first bad line (a header without left and right, an unknown or repeated column, a row with too
// few or too many fields, an empty path, a control character, a bad angle) and for a list with
// no rows or more than kMaxImageListRows. ReadImageList reads a regular file of at most
// kMaxTextFileBytes (base/file_read.h) first.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace qs {

inline constexpr std::size_t kMaxImageListRows = 100000;

struct ImageListRow {
  int line = 0;             // 1-based line of the file
  std::string left, right;  // paths as written
  std::vector<double> angles_rad;  // a1 a2 a3 [a4] when the header has them, else empty
};

struct ImageList {
  bool has_angles = false;  // the header has a1, a2, a3
  std::vector<ImageListRow> rows;
};

ImageList ParseImageList(const std::string& text, const std::string& source);
ImageList ReadImageList(const std::string& path);

}  // namespace qs
