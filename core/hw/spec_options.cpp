#include "core/hw/spec_options.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace qs {
namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string::size_type start = 0;
  for (;;) {
    const auto pos = s.find(sep, start);
    out.push_back(s.substr(start, pos == std::string::npos ? std::string::npos : pos - start));
    if (pos == std::string::npos) return out;
    start = pos + 1;
  }
}

bool ValidKey(const std::string& k) {
  if (k.empty()) return false;
  for (char c : k)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

}  // namespace

SpecOptions SpecOptions::Parse(const std::string& kind, const std::string& argument) {
  SpecOptions o;
  o.kind_ = kind;
  if (argument.empty()) return o;
  std::vector<std::string> parts = Split(argument, ';');
  // An argument of options only ("hid=sim;cameras=0,2"): the first segment is an option too.
  const auto eq0 = parts[0].find('=');
  if (eq0 != std::string::npos && ValidKey(parts[0].substr(0, eq0))) parts.insert(parts.begin(), std::string());
  if (!parts[0].empty()) {
    for (const std::string& item : Split(parts[0], ',')) {
      if (item.empty()) throw std::invalid_argument("source '" + kind + "': an empty item in '" + parts[0] + "'");
      o.items_.push_back(item);
    }
  }
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    if (p.empty()) continue;  // "a;;b=1" or a trailing ';'
    const auto eq = p.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument("source '" + kind + "': option '" + p + "' is not key=value");
    const std::string key = p.substr(0, eq);
    if (!ValidKey(key))
      throw std::invalid_argument("source '" + kind + "': option key '" + key + "' is not lower-case [a-z0-9_]");
    if (o.options_.count(key)) throw std::invalid_argument("source '" + kind + "': option '" + key + "' given twice");
    o.options_[key] = p.substr(eq + 1);
  }
  return o;
}

std::string SpecOptions::Text(const std::string& key, const std::string& fallback) const {
  const auto it = options_.find(key);
  return it == options_.end() ? fallback : it->second;
}

double SpecOptions::Number(const std::string& key, double fallback, double lo, double hi) const {
  const auto it = options_.find(key);
  if (it == options_.end()) return fallback;
  const std::string& t = it->second;
  errno = 0;
  char* end = nullptr;
  const double v = t.empty() ? NAN : std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size() || errno == ERANGE || !std::isfinite(v) || v < lo || v > hi) {
    char range[96];
    std::snprintf(range, sizeof range, "%g to %g", lo, hi);
    throw std::invalid_argument("source '" + kind_ + "': option " + key + "='" + t + "': expected a number from " +
                                range);
  }
  return v;
}

int SpecOptions::Integer(const std::string& key, int fallback, int lo, int hi) const {
  const auto it = options_.find(key);
  if (it == options_.end()) return fallback;
  const std::string& t = it->second;
  bool ok = !t.empty() && t.size() <= 10;
  for (std::size_t i = 0; ok && i < t.size(); ++i) ok = (t[i] >= '0' && t[i] <= '9') || (i == 0 && t[i] == '-' && t.size() > 1);
  const long v = ok ? std::strtol(t.c_str(), nullptr, 10) : 0;
  if (!ok || v < lo || v > hi)
    throw std::invalid_argument("source '" + kind_ + "': option " + key + "='" + t + "': expected an integer from " +
                                std::to_string(lo) + " to " + std::to_string(hi));
  return static_cast<int>(v);
}

bool SpecOptions::Size(const std::string& key, int* width, int* height) const {
  const auto it = options_.find(key);
  if (it == options_.end()) return false;
  const std::string& t = it->second;
  const auto x = t.find('x');
  auto digits = [](const std::string& s) {
    if (s.empty() || s.size() > 5 || s[0] == '0') return -1;
    for (char c : s)
      if (c < '0' || c > '9') return -1;
    const int v = std::atoi(s.c_str());
    return v >= 1 && v <= 16384 ? v : -1;
  };
  const int w = x == std::string::npos ? -1 : digits(t.substr(0, x));
  const int h = x == std::string::npos ? -1 : digits(t.substr(x + 1));
  if (w < 0 || h < 0)
    throw std::invalid_argument("source '" + kind_ + "': option " + key + "='" + t +
                                "': expected WIDTHxHEIGHT, each from 1 to 16384 (e.g. 640x480)");
  *width = w;
  *height = h;
  return true;
}

void SpecOptions::RejectUnknown(const std::vector<std::string>& known) const {
  for (const auto& [key, value] : options_) {
    bool found = false;
    for (const std::string& k : known) found = found || k == key;
    if (!found) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw std::invalid_argument("source '" + kind_ + "': unknown option '" + key + "' (known: " +
                                  (list.empty() ? "none" : list) + ")");
    }
  }
}

std::string SpecOptions::OptionsExcept(const std::vector<std::string>& except) const {
  std::string s;
  for (const auto& [key, value] : options_)
    if (std::find(except.begin(), except.end(), key) == except.end()) s += ";" + key + "=" + value;
  return s;
}

std::string SpecOptions::ToString() const {
  std::string s;
  for (std::size_t i = 0; i < items_.size(); ++i) s += (i ? "," : "") + items_[i];
  for (const auto& [key, value] : options_) s += (s.empty() && items_.empty() ? "" : ";") + key + "=" + value;
  return s;
}

}  // namespace qs
