// Finding the user's image pairs on disk, one way for every reader: `calibrate --pairs`, the
// calibration wizard's folder, the `images:` source, and the CSV lists of `height --list`.
//
//   FindLeftRightPairs  left<KEY>.EXT and right<KEY>.EXT in one folder (prefix and extension
//                       case-insensitive, EXT one of `extensions`), paired by KEY, sorted by KEY;
//                       a file without its partner is left out.
//   SplitCsvLine        one line of a list file: fields split at ',', spaces and a trailing CR
//                       trimmed (no quoting: paths with commas are not supported).
//
// Errors: FindLeftRightPairs throws std::filesystem::filesystem_error when the folder cannot be
// listed; the callers word the message for their own option.
#pragma once

#include <string>
#include <vector>

namespace qs {

struct NamedImagePair {
  std::string key;          // "01" for left01.png / right01.png
  std::string left, right;  // paths
};

std::vector<NamedImagePair> FindLeftRightPairs(const std::string& dir,
                                               const std::vector<std::string>& extensions = {".png", ".jpg", ".jpeg"});

std::vector<std::string> SplitCsvLine(const std::string& line);

}  // namespace qs
