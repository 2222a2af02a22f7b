#include "core/io/jpeg_quality.h"

#include <cmath>
#include <limits>

#include "core/io/image_header.h"

namespace qs {
namespace {

// ITU-T T.81 Annex K, table K.1 (luminance), natural order.
constexpr std::array<int, 64> kK1 = {16, 11, 10, 16, 24,  40,  51,  61,   //
                                     12, 12, 14, 19, 26,  58,  60,  55,   //
                                     14, 13, 16, 24, 40,  57,  69,  56,   //
                                     14, 17, 22, 29, 51,  87,  80,  62,   //
                                     18, 22, 37, 56, 68,  109, 103, 77,   //
                                     24, 35, 55, 64, 81,  104, 113, 92,   //
                                     49, 64, 78, 87, 103, 121, 120, 101,  //
                                     72, 92, 95, 98, 112, 100, 103, 99};

// The natural index of the k-th coefficient in zigzag order (T.81 figure A.6).
constexpr std::array<int, 64> kZigzagToNatural = {
    0,  1,  8,  16, 9,  2,  3,  10, 17, 24, 32, 25, 18, 11, 4,  5,   //
    12, 19, 26, 33, 40, 48, 41, 34, 27, 20, 13, 6,  7,  14, 21, 28,  //
    35, 42, 49, 56, 57, 50, 43, 36, 29, 22, 15, 23, 30, 37, 44, 51,  //
    58, 59, 52, 45, 38, 31, 39, 46, 53, 60, 61, 54, 47, 55, 62, 63};

constexpr int kQualityMin = 1, kQualityMax = 100;

// One DQT segment's tables (payload p, n bytes): false when malformed. *table gets the luminance
// table in natural order: the first with id 0 (*have_id0), else the first of all (*have_any).
bool ReadDqt(const std::uint8_t* p, std::size_t n, bool* have_id0, bool* have_any,
             std::array<int, 64>* table) {
  std::size_t pos = 0;
  if (n == 0) return false;
  while (pos < n) {
    const int pq = p[pos] >> 4, tq = p[pos] & 0x0F;
    if (pq > 1 || tq > 3) return false;
    const std::size_t entry_bytes = pq == 0 ? 1 : 2;
    if (n - pos - 1 < 64 * entry_bytes) return false;
    const std::uint8_t* e = p + pos + 1;
    std::array<int, 64> natural{};
    for (int k = 0; k < 64; ++k) {
      const int v = pq == 0 ? e[k] : (e[2 * k] << 8) | e[2 * k + 1];
      if (v == 0) return false;
      natural[static_cast<std::size_t>(kZigzagToNatural[static_cast<std::size_t>(k)])] = v;
    }
    if ((tq == 0 && !*have_id0) || !*have_any) {
      *table = natural;
      *have_id0 = *have_id0 || tq == 0;
      *have_any = true;
    }
    pos += 1 + 64 * entry_bytes;
  }
  return true;
}

}  // namespace

std::array<int, 64> IjgLuminanceTable(int quality, int max_entry) {
  const int q = quality < kQualityMin ? kQualityMin : quality > kQualityMax ? kQualityMax : quality;
  const long scale = q < 50 ? 5000 / q : 200 - 2 * q;  // jpeg_quality_scaling (jcparam.c)
  std::array<int, 64> out{};
  for (std::size_t i = 0; i < 64; ++i) {
    long v = (kK1[i] * scale + 50) / 100;  // jpeg_add_quant_table
    if (v < 1) v = 1;
    if (v > max_entry) v = max_entry;
    out[i] = static_cast<int>(v);
  }
  return out;
}

JpegQualityFit FitJpegQuality(const std::array<int, 64>& table_natural) {
  JpegQualityFit best;
  double best_sq = std::numeric_limits<double>::infinity();
  for (const int max_entry : {255, 32767}) {
    for (int q = kQualityMin; q <= kQualityMax; ++q) {
      const std::array<int, 64> t = IjgLuminanceTable(q, max_entry);
      double sq = 0.0;
      for (std::size_t i = 0; i < 64; ++i) {
        const double d =
            std::log(static_cast<double>(table_natural[i] < 1 ? 1 : table_natural[i])) -
            std::log(static_cast<double>(t[i]));
        sq += d * d;
      }
      if (t == table_natural) return JpegQualityFit{q, true, 0.0};
      if (sq < best_sq) {
        best_sq = sq;
        best.quality = q;
        best.rms_log = std::sqrt(sq / 64.0);
      }
    }
  }
  return best;
}

std::optional<int> EstimateJpegQuality(const std::uint8_t* data, std::size_t size) {
  bool have_id0 = false, have_any = false, malformed = false;
  std::array<int, 64> table{};
  const ImageHeader h =
      WalkJpegSegments(data, size, [&](int marker, const std::uint8_t* p, std::size_t n) {
        if (marker == 0xDB && !malformed && !ReadDqt(p, n, &have_id0, &have_any, &table))
          malformed = true;
      });
  if (!h.ok() || malformed || !have_any) return std::nullopt;
  return FitJpegQuality(table).quality;
}

int JpegQualityOrZero(const std::vector<std::uint8_t>* bytes) {
  if (bytes == nullptr) return 0;
  return EstimateJpegQuality(bytes->data(), bytes->size()).value_or(0);
}

}  // namespace qs
