#include "core/io/pair_files.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <sstream>

namespace qs {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

std::vector<NamedImagePair> FindLeftRightPairs(const std::string& dir, const std::vector<std::string>& extensions) {
  namespace fs = std::filesystem;
  std::map<std::string, NamedImagePair> by_key;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = Lower(entry.path().extension().string());
    if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) continue;
    const std::string stem = entry.path().stem().string(), lower = Lower(stem);
    if (lower.rfind("left", 0) == 0) {
      NamedImagePair& p = by_key[stem.substr(4)];
      p.key = stem.substr(4);
      p.left = entry.path().string();
    } else if (lower.rfind("right", 0) == 0) {
      NamedImagePair& p = by_key[stem.substr(5)];
      p.key = stem.substr(5);
      p.right = entry.path().string();
    }
  }
  std::vector<NamedImagePair> pairs;
  for (auto& [key, p] : by_key)
    if (!p.left.empty() && !p.right.empty()) pairs.push_back(p);
  return pairs;
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) {
    while (!item.empty() && (item.back() == '\r' || item.back() == ' ')) item.pop_back();
    while (!item.empty() && item.front() == ' ') item.erase(item.begin());
    f.push_back(item);
  }
  return f;
}

}  // namespace qs
