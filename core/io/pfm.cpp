#include "core/io/pfm.h"

#include "core/base/atomic_file.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <utility>
#include <vector>
#include <optional>

#include "core/base/file_read.h"
#include "core/base/strict_number.h"

namespace qs {
namespace {

bool HostIsLittleEndian() {
  const std::uint32_t one = 1;
  unsigned char b = 0;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

void SwapBytes(float* v) {
  unsigned char b[4];
  std::memcpy(b, v, 4);
  std::swap(b[0], b[3]);
  std::swap(b[1], b[2]);
  std::memcpy(v, b, 4);
}

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw PfmError(path + ": " + what);
}

// The next whitespace-separated token of the header starting at *pos; empty at the end.
std::string Token(const std::string& bytes, std::size_t* pos) {
  while (*pos < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[*pos]))) ++*pos;
  const std::size_t start = *pos;
  while (*pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[*pos])) &&
         *pos - start < 64)
    ++*pos;
  return bytes.substr(start, *pos - start);
}

}  // namespace

cv::Mat ParsePfm(const std::string& bytes, const std::string& path) {
  std::size_t pos = 0;
  const std::string magic = Token(bytes, &pos);
  if (magic == "PF") Fail(path, "colour PFM (\"PF\") found, expected a grey one (\"Pf\")");
  if (magic != "Pf") Fail(path, "not a PFM file: expected the magic \"Pf\"");
  const std::string ws = Token(bytes, &pos), hs = Token(bytes, &pos), ss = Token(bytes, &pos);
  const std::optional<std::int64_t> w = ParseStrictInteger(ws), h = ParseStrictInteger(hs);
  const std::optional<double> scale = ParseStrictDecimal(ss);
  if (!w || !h || !scale) {
    Fail(path, "malformed header: expected \"Pf\", width, height (decimal integers) and scale "
               "(a decimal number), got '" + ws + " " + hs + " " + ss + "'");
  }
  if (*w <= 0 || *h <= 0) {
    Fail(path, "header: expected a width and height of at least 1 px, got " + ws + " x " + hs);
  }
  // The budget is checked on the header, before anything the size implies is allocated.
  if (*w > kMaxPfmSidePx || *h > kMaxPfmSidePx || *w * *h > kMaxPfmPixels) {
    Fail(path, "header: expected at most " + std::to_string(kMaxPfmPixels) + " pixels (" +
                   std::to_string(kMaxPfmSidePx) + " px a side), got " + ws + " x " + hs);
  }
  if (*scale == 0.0) Fail(path, "header: expected a non-zero finite scale, got " + ss);
  // Exactly one whitespace character separates the header from the data.
  if (pos >= bytes.size() || !std::isspace(static_cast<unsigned char>(bytes[pos])))
    Fail(path, "header: no data after the scale");
  ++pos;
  const long width = static_cast<long>(*w), height = static_cast<long>(*h);
  const std::size_t count = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const std::size_t expected = count * sizeof(float), found = bytes.size() - pos;
  if (found < expected) {
    Fail(path, "truncated: expected " + std::to_string(expected) + " bytes of data for " + ws +
                   " x " + hs + ", found " + std::to_string(found));
  }
  if (found > expected) {
    Fail(path, "expected " + std::to_string(expected) + " bytes of data for " + ws + " x " + hs +
                   ", found " + std::to_string(found) + " (" + std::to_string(found - expected) +
                   " bytes after the last row)");
  }
  const bool file_little = *scale < 0;
  const bool swap = file_little != HostIsLittleEndian();
  cv::Mat image(static_cast<int>(height), static_cast<int>(width), CV_32FC1);
  const char* data = bytes.data() + pos;
  for (int r = 0; r < image.rows; ++r) {
    float* row = image.ptr<float>(image.rows - 1 - r);  // bottom-to-top on disk
    std::memcpy(row, data + static_cast<std::size_t>(r) * static_cast<std::size_t>(image.cols) * sizeof(float),
                static_cast<std::size_t>(image.cols) * sizeof(float));
    if (swap) {
      for (int c = 0; c < image.cols; ++c) SwapBytes(&row[c]);
    }
  }
  return image;
}

cv::Mat ReadPfm(const std::string& path) {
  std::string bytes;
  try {
    bytes = ReadInputFile(path, kMaxPfmBytes, "PFM");
  } catch (const PfmError&) {
    throw;
  } catch (const InputError& e) {
    throw PfmError(e.what());
  }
  return ParsePfm(bytes, path);
}

void WritePfm(const std::string& path, const cv::Mat& image) {
  if (image.empty() || image.type() != CV_32FC1) {
    throw std::invalid_argument("WritePfm: expected a non-empty CV_32FC1 image");
  }
  // Whole or not at all: an earlier file is replaced only by a complete one.
  AtomicFile file = [&] {
    try {
      return AtomicFile(path);
    } catch (const OutputError& e) {
      throw PfmError(e.what());
    }
  }();
  std::ostream& out = file.stream();
  const std::string header =
      "Pf\n" + std::to_string(image.cols) + " " + std::to_string(image.rows) + "\n-1\n";
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  const bool swap = !HostIsLittleEndian();
  std::vector<float> row(static_cast<std::size_t>(image.cols));
  for (int r = image.rows - 1; r >= 0; --r) {
    std::memcpy(row.data(), image.ptr<float>(r), row.size() * sizeof(float));
    if (swap) {
      for (float& v : row) SwapBytes(&v);
    }
    out.write(reinterpret_cast<const char*>(row.data()),
              static_cast<std::streamsize>(row.size() * sizeof(float)));
  }
  try {
    file.Commit();
  } catch (const OutputError& e) {
    throw PfmError(e.what());
  }
}

}  // namespace qs
