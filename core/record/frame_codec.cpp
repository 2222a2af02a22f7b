#include "core/record/frame_codec.h"

#include <lz4.h>
#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "core/io/image_file.h"

namespace qs {
namespace {

// ---------------------------------------------------------------------------------------------
// Errors

[[noreturn]] void Fail(const std::string& codec, const std::string& what) {
  throw std::runtime_error("frame codec '" + codec + "': " + what);
}

void CheckImage(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw std::invalid_argument("frame codec: the image must be a non-empty CV_8UC3 (BGR) image");
  if (bgr.cols > kMaxImageSide || bgr.rows > kMaxImageSide)
    throw std::invalid_argument("frame codec: the image is larger than " +
                                std::to_string(kMaxImageSide) + " px on a side");
}

// The decoded size from the stored width and height, refused before anything is allocated.
std::size_t CheckedPixelBytes(const EncodedImage& image) {
  if (image.width < 1 || image.height < 1 || image.width > kMaxImageSide ||
      image.height > kMaxImageSide)
    Fail(image.codec, "image size " + std::to_string(image.width) + "x" +
                          std::to_string(image.height) + " outside 1..." +
                          std::to_string(kMaxImageSide));
  return static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3;
}

// ---------------------------------------------------------------------------------------------
// Lossless: predictor, layout, entropy coder.
//
// Predictors follow PNG: neighbours outside the image are 0, a the left pixel's byte of the same
// channel, b the one above, c the one above-left. Residual = byte - prediction (mod 256).

enum class Predictor { kNone, kSub, kUp, kAvg, kPaeth, kMed };
enum class Entropy { kZstd, kLz4 };

struct LosslessMethod {
  Entropy entropy = Entropy::kZstd;
  Predictor predictor = Predictor::kNone;
  bool planar = false;  // residuals as three planes (all B, all G, all R) instead of interleaved
  bool gdiff = false;   // B and R residuals stored minus the G residual (colour decorrelation)
};

struct PredNone {
  static std::uint8_t P(std::uint8_t, std::uint8_t, std::uint8_t) { return 0; }
};
struct PredSub {
  static std::uint8_t P(std::uint8_t a, std::uint8_t, std::uint8_t) { return a; }
};
struct PredUp {
  static std::uint8_t P(std::uint8_t, std::uint8_t b, std::uint8_t) { return b; }
};
struct PredAvg {
  static std::uint8_t P(std::uint8_t a, std::uint8_t b, std::uint8_t) {
    return static_cast<std::uint8_t>((a + b) >> 1);
  }
};
// Written as selects without branches: on noisy images the branches of the textbook forms are
// unpredictable, and decoding (a serial chain through the left neighbour) took 8-9 ms a
// 640x480 image with them, against about 1 ms without.
struct PredPaeth {
  static std::uint8_t P(std::uint8_t a, std::uint8_t b, std::uint8_t c) {
    const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
    const int bc = pb <= pc ? b : c;
    return static_cast<std::uint8_t>(pa <= pb && pa <= pc ? a : bc);
  }
};
// LOCO-I's median edge detector: min(a, b) when c >= max(a, b), max(a, b) when c <= min(a, b),
// else a + b - c; which is a + b - c clamped to [min(a, b), max(a, b)].
struct PredMed {
  static std::uint8_t P(std::uint8_t a, std::uint8_t b, std::uint8_t c) {
    const int lo = std::min<int>(a, b), hi = std::max<int>(a, b), g = a + b - c;
    return static_cast<std::uint8_t>(std::min(std::max(g, lo), hi));
  }
};

// Residuals of one row of n = 3 * width bytes; prev is the row above (zeros for the first row).
template <class Pred>
void ResidualRow(const std::uint8_t* cur, const std::uint8_t* prev, int n, std::uint8_t* out) {
  for (int i = 0; i < 3 && i < n; ++i)
    out[i] = static_cast<std::uint8_t>(cur[i] - Pred::P(0, prev[i], 0));
  for (int i = 3; i < n; ++i)
    out[i] = static_cast<std::uint8_t>(cur[i] - Pred::P(cur[i - 3], prev[i], prev[i - 3]));
}

// The inverse: cur from residuals (in place is not allowed: res and cur differ).
template <class Pred>
void ReconstructRow(const std::uint8_t* res, const std::uint8_t* prev, int n, std::uint8_t* cur) {
  for (int i = 0; i < 3 && i < n; ++i)
    cur[i] = static_cast<std::uint8_t>(res[i] + Pred::P(0, prev[i], 0));
  for (int i = 3; i < n; ++i)
    cur[i] = static_cast<std::uint8_t>(res[i] + Pred::P(cur[i - 3], prev[i], prev[i - 3]));
}

// Interleaved residuals of a row to / from the three planes at pixel offset p.
void ScatterRow(const std::uint8_t* row, int width, std::uint8_t* planes, std::size_t plane_size,
                std::size_t p) {
  std::uint8_t* b = planes + p;
  std::uint8_t* g = b + plane_size;
  std::uint8_t* r = g + plane_size;
  for (int x = 0; x < width; ++x) {
    b[x] = row[3 * x];
    g[x] = row[3 * x + 1];
    r[x] = row[3 * x + 2];
  }
}
void GatherRow(const std::uint8_t* planes, std::size_t plane_size, std::size_t p, int width,
               std::uint8_t* row) {
  const std::uint8_t* b = planes + p;
  const std::uint8_t* g = b + plane_size;
  const std::uint8_t* r = g + plane_size;
  for (int x = 0; x < width; ++x) {
    row[3 * x] = b[x];
    row[3 * x + 1] = g[x];
    row[3 * x + 2] = r[x];
  }
}

void GDiffRow(std::uint8_t* row, int width, int sign) {
  for (int x = 0; x < width; ++x) {
    row[3 * x] = static_cast<std::uint8_t>(row[3 * x] + sign * row[3 * x + 1]);
    row[3 * x + 2] = static_cast<std::uint8_t>(row[3 * x + 2] + sign * row[3 * x + 1]);
  }
}

template <class Pred>
void Residuals(const cv::Mat& bgr, const LosslessMethod& m, std::uint8_t* out) {
  const int w = bgr.cols, n = 3 * bgr.cols;
  const std::size_t plane_size =
      static_cast<std::size_t>(bgr.cols) * static_cast<std::size_t>(bgr.rows);
  std::vector<std::uint8_t> zeros(static_cast<std::size_t>(n), 0), row(static_cast<std::size_t>(n));
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* prev = y > 0 ? bgr.ptr<std::uint8_t>(y - 1) : zeros.data();
    const std::size_t p = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    std::uint8_t* dst = m.planar ? row.data() : out + 3 * p;
    ResidualRow<Pred>(bgr.ptr<std::uint8_t>(y), prev, n, dst);
    if (m.gdiff) GDiffRow(dst, w, -1);
    if (m.planar) ScatterRow(row.data(), w, out, plane_size, p);
  }
}

template <class Pred>
void Reconstruct(const std::uint8_t* res, const LosslessMethod& m, cv::Mat* bgr) {
  const int w = bgr->cols, n = 3 * bgr->cols;
  const std::size_t plane_size =
      static_cast<std::size_t>(bgr->cols) * static_cast<std::size_t>(bgr->rows);
  std::vector<std::uint8_t> zeros(static_cast<std::size_t>(n), 0), row(static_cast<std::size_t>(n));
  for (int y = 0; y < bgr->rows; ++y) {
    const std::uint8_t* prev = y > 0 ? bgr->ptr<std::uint8_t>(y - 1) : zeros.data();
    const std::size_t p = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    const std::uint8_t* src = res + 3 * p;
    if (m.planar) {
      GatherRow(res, plane_size, p, w, row.data());
      src = row.data();
    } else if (m.gdiff) {
      std::memcpy(row.data(), res + 3 * p, static_cast<std::size_t>(n));
      src = row.data();
    }
    if (m.gdiff) GDiffRow(row.data(), w, +1);
    ReconstructRow<Pred>(src, prev, n, bgr->ptr<std::uint8_t>(y));
  }
}

template <class F>
void WithPredictor(Predictor p, F&& f) {
  switch (p) {
    case Predictor::kNone:
      return f(PredNone{});
    case Predictor::kSub:
      return f(PredSub{});
    case Predictor::kUp:
      return f(PredUp{});
    case Predictor::kAvg:
      return f(PredAvg{});
    case Predictor::kPaeth:
      return f(PredPaeth{});
    case Predictor::kMed:
      return f(PredMed{});
  }
}

// "zstd-med-planar-bgr8" -> method; false for a name outside the grammar.
bool ParseLosslessName(const std::string& name, LosslessMethod* m) {
  static const char kSuffix[] = "-bgr8";
  const std::size_t ns = sizeof(kSuffix) - 1;
  if (name.size() <= ns || name.compare(name.size() - ns, ns, kSuffix) != 0) return false;
  std::string rest = name.substr(0, name.size() - ns);
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const std::size_t dash = rest.find('-', start);
    parts.push_back(
        rest.substr(start, dash == std::string::npos ? std::string::npos : dash - start));
    if (dash == std::string::npos) break;
    start = dash + 1;
  }
  if (parts[0] == "zstd")
    m->entropy = Entropy::kZstd;
  else if (parts[0] == "lz4")
    m->entropy = Entropy::kLz4;
  else
    return false;
  std::size_t i = 1;
  m->predictor = Predictor::kNone;
  m->planar = false;
  if (i < parts.size()) {
    static const std::pair<const char*, Predictor> kPreds[] = {{"sub", Predictor::kSub},
                                                               {"up", Predictor::kUp},
                                                               {"avg", Predictor::kAvg},
                                                               {"paeth", Predictor::kPaeth},
                                                               {"med", Predictor::kMed}};
    for (const auto& [token, pred] : kPreds)
      if (parts[i] == token) {
        m->predictor = pred;
        ++i;
        break;
      }
  }
  m->gdiff = false;
  if (i < parts.size() && parts[i] == "gdiff") {
    m->gdiff = true;
    ++i;
  }
  if (i < parts.size() && parts[i] == "planar") {
    m->planar = true;
    ++i;
  }
  return i == parts.size();
}

std::vector<std::uint8_t> ZstdCompress(const std::vector<std::uint8_t>& src, int level) {
  // A context for each image: reusing one per thread saves under 1 % at 640x480 (measured:
  // frame_codec_bench, zstd_context/reused against /fresh), so none is kept.
  const std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> owner(ZSTD_createCCtx(),
                                                                   &ZSTD_freeCCtx);
  ZSTD_CCtx* cctx = owner.get();
  if (cctx == nullptr) throw std::bad_alloc();
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 1);
  std::vector<std::uint8_t> out(ZSTD_compressBound(src.size()));
  const std::size_t n = ZSTD_compress2(cctx, out.data(), out.size(), src.data(), src.size());
  if (ZSTD_isError(n))
    throw std::runtime_error(std::string("frame codec: zstd: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

struct Span {
  const std::uint8_t* data;
  std::size_t size;
};

void ZstdDecompress(const std::string& codec, Span src, std::vector<std::uint8_t>* dst) {
  // One frame of exactly the expected content size, nothing after it.
  const unsigned long long content = ZSTD_getFrameContentSize(src.data, src.size);
  if (content == ZSTD_CONTENTSIZE_ERROR || content == ZSTD_CONTENTSIZE_UNKNOWN)
    Fail(codec, "not a zstd frame with its size");
  if (content != dst->size())
    Fail(codec, "zstd frame holds " + std::to_string(content) + " bytes, expected " +
                    std::to_string(dst->size()));
  const std::size_t frame = ZSTD_findFrameCompressedSize(src.data, src.size);
  if (ZSTD_isError(frame)) Fail(codec, std::string("zstd: ") + ZSTD_getErrorName(frame));
  if (frame != src.size)
    Fail(codec, std::to_string(src.size - frame) + " bytes after the zstd frame");
  const std::size_t n = ZSTD_decompress(dst->data(), dst->size(), src.data, src.size);
  if (ZSTD_isError(n)) Fail(codec, std::string("zstd: ") + ZSTD_getErrorName(n));
  if (n != dst->size()) Fail(codec, "zstd frame decoded to " + std::to_string(n) + " bytes");
}

std::vector<std::uint8_t> Lz4Compress(const std::vector<std::uint8_t>& src) {
  if (src.size() > static_cast<std::size_t>(LZ4_MAX_INPUT_SIZE))
    throw std::invalid_argument("frame codec: too large for lz4");
  std::vector<std::uint8_t> out(
      static_cast<std::size_t>(LZ4_compressBound(static_cast<int>(src.size()))));
  const int n = LZ4_compress_default(reinterpret_cast<const char*>(src.data()),
                                     reinterpret_cast<char*>(out.data()),
                                     static_cast<int>(src.size()), static_cast<int>(out.size()));
  if (n <= 0) throw std::runtime_error("frame codec: lz4 compression failed");
  out.resize(static_cast<std::size_t>(n));
  return out;
}

void Lz4Decompress(const std::string& codec, Span src, std::vector<std::uint8_t>* dst) {
  if (src.size == 0 || src.size > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    Fail(codec, "no lz4 block");
  const int n = LZ4_decompress_safe(reinterpret_cast<const char*>(src.data),
                                    reinterpret_cast<char*>(dst->data()),
                                    static_cast<int>(src.size), static_cast<int>(dst->size()));
  if (n < 0) Fail(codec, "corrupt or truncated lz4 block");
  if (static_cast<std::size_t>(n) != dst->size())
    Fail(codec, "lz4 block decoded to " + std::to_string(n) + " bytes, expected " +
                    std::to_string(dst->size()));
}

// The compressed residuals follow a header of the image's width and height (uint32
// little-endian each), so that bytes read back under another size of the same pixel count are
// refused rather than decoded into a sheared image.
constexpr std::size_t kSizeHeaderBytes = 8;

void PutU32(std::uint32_t v, std::uint8_t* out) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t GetU32(const std::uint8_t* in) {
  return std::uint32_t{in[0]} | (std::uint32_t{in[1]} << 8) | (std::uint32_t{in[2]} << 16) |
         (std::uint32_t{in[3]} << 24);
}

EncodedImage EncodeWithMethod(const cv::Mat& bgr, const std::string& codec, const LosslessMethod& m,
                              int level) {
  std::vector<std::uint8_t> residuals(bgr.total() * 3);
  WithPredictor(m.predictor,
                [&](auto pred) { Residuals<decltype(pred)>(bgr, m, residuals.data()); });
  const std::vector<std::uint8_t> packed =
      m.entropy == Entropy::kZstd ? ZstdCompress(residuals, level) : Lz4Compress(residuals);
  EncodedImage out{codec, bgr.cols, bgr.rows,
                   std::vector<std::uint8_t>(kSizeHeaderBytes + packed.size())};
  PutU32(static_cast<std::uint32_t>(bgr.cols), out.bytes.data());
  PutU32(static_cast<std::uint32_t>(bgr.rows), out.bytes.data() + 4);
  std::memcpy(out.bytes.data() + kSizeHeaderBytes, packed.data(), packed.size());
  return out;
}

cv::Mat DecodeWithMethod(const EncodedImage& image, const LosslessMethod& m) {
  std::vector<std::uint8_t> residuals(CheckedPixelBytes(image));
  if (image.bytes.size() < kSizeHeaderBytes) Fail(image.codec, "no size header");
  const std::uint32_t w = GetU32(image.bytes.data()), h = GetU32(image.bytes.data() + 4);
  if (w != static_cast<std::uint32_t>(image.width) || h != static_cast<std::uint32_t>(image.height))
    Fail(image.codec, "the bytes hold a " + std::to_string(w) + "x" + std::to_string(h) +
                          " image, expected " + std::to_string(image.width) + "x" +
                          std::to_string(image.height));
  const Span packed{image.bytes.data() + kSizeHeaderBytes, image.bytes.size() - kSizeHeaderBytes};
  if (m.entropy == Entropy::kZstd)
    ZstdDecompress(image.codec, packed, &residuals);
  else
    Lz4Decompress(image.codec, packed, &residuals);
  cv::Mat bgr(image.height, image.width, CV_8UC3);
  WithPredictor(m.predictor,
                [&](auto pred) { Reconstruct<decltype(pred)>(residuals.data(), m, &bgr); });
  return bgr;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

FrameEncoding FrameEncoding::Parse(const std::string& text) {
  const auto bad = [&] {
    return std::invalid_argument(
        "frame encoding '" + text +
        "': expected lossless, jpeg, jpeg:Q (Q an integer 1..100) or none");
  };
  FrameEncoding e;
  if (text == "lossless") return e;
  if (text == "none") {
    e.kind = Kind::kNone;
    return e;
  }
  if (text == "jpeg") {
    e.kind = Kind::kJpeg;
    return e;
  }
  if (text.rfind("jpeg:", 0) == 0) {
    const std::string q = text.substr(5);
    if (q.empty() || q.size() > 3 ||
        !std::all_of(q.begin(), q.end(), [](char c) { return c >= '0' && c <= '9'; }))
      throw bad();
    const int quality = std::stoi(q);
    if (quality < 1 || quality > 100) throw bad();
    e.kind = Kind::kJpeg;
    e.jpeg_quality = quality;
    return e;
  }
  throw bad();
}

std::string FrameEncoding::ToString() const {
  switch (kind) {
    case Kind::kLossless:
      return "lossless";
    case Kind::kJpeg:
      return "jpeg:" + std::to_string(jpeg_quality);
    case Kind::kNone:
      return "none";
  }
  return "lossless";
}

EncodedImage EncodeLossless(const cv::Mat& bgr, const std::string& codec, int zstd_level) {
  CheckImage(bgr);
  if (codec == "raw-bgr8") {
    EncodedImage out{codec, bgr.cols, bgr.rows, std::vector<std::uint8_t>(bgr.total() * 3)};
    const std::size_t row_bytes = static_cast<std::size_t>(bgr.cols) * 3;
    for (int y = 0; y < bgr.rows; ++y)
      std::memcpy(out.bytes.data() + static_cast<std::size_t>(y) * row_bytes, bgr.ptr(y),
                  row_bytes);
    return out;
  }
  if (codec == "png") {
    EncodedImage out{codec, bgr.cols, bgr.rows, {}};
    cv::imencode(".png", bgr, out.bytes, {cv::IMWRITE_PNG_COMPRESSION, 1});
    return out;
  }
  LosslessMethod m;
  if (!ParseLosslessName(codec, &m))
    throw std::invalid_argument("frame codec '" + codec + "': not a lossless codec");
  return EncodeWithMethod(bgr, codec, m, zstd_level);
}

EncodedImage EncodeImage(const cv::Mat& bgr, const FrameEncoding& encoding) {
  CheckImage(bgr);
  switch (encoding.kind) {
    case FrameEncoding::Kind::kLossless:
      return EncodeLossless(bgr, kDefaultLosslessCodec);
    case FrameEncoding::Kind::kJpeg: {
      if (encoding.jpeg_quality < 1 || encoding.jpeg_quality > 100)
        throw std::invalid_argument("frame codec 'jpeg': quality " +
                                    std::to_string(encoding.jpeg_quality) + " outside 1..100");
      EncodedImage out{"jpeg", bgr.cols, bgr.rows, {}};
      cv::imencode(".jpg", bgr, out.bytes, {cv::IMWRITE_JPEG_QUALITY, encoding.jpeg_quality});
      return out;
    }
    case FrameEncoding::Kind::kNone:
      return EncodedImage{"none", bgr.cols, bgr.rows, {}};
  }
  throw std::invalid_argument("frame codec: unknown encoding kind");
}

EncodedImage StoreJpeg(const std::vector<std::uint8_t>& jpeg, int width, int height) {
  EncodedImage out{"jpeg", width, height, {}};
  CheckedPixelBytes(out);
  const std::string error =
      DecodeStrictJpeg(jpeg.data(), jpeg.size(), ImageMode::kColour, width, height, nullptr);
  if (!error.empty()) Fail("jpeg", error);
  out.bytes = jpeg;
  return out;
}

cv::Mat DecodeImage(const EncodedImage& image) {
  if (image.codec == "none")
    Fail(image.codec, "the frame was not stored (recorded with --frames none)");
  const std::size_t pixel_bytes = CheckedPixelBytes(image);
  if (image.codec == "raw-bgr8") {
    if (image.bytes.size() != pixel_bytes)
      Fail(image.codec,
           std::to_string(image.bytes.size()) + " bytes, expected " + std::to_string(pixel_bytes));
    cv::Mat bgr(image.height, image.width, CV_8UC3);
    std::memcpy(bgr.data, image.bytes.data(), pixel_bytes);
    return bgr;
  }
  if (image.codec == "jpeg") {
    cv::Mat bgr;
    const std::string error = DecodeStrictJpeg(image.bytes.data(), image.bytes.size(),
                                               ImageMode::kColour, image.width, image.height, &bgr);
    if (!error.empty()) Fail(image.codec, error);
    return bgr;
  }
  if (image.codec == "png") {
    const ImageHeader h = ParseImageHeader(image.bytes.data(), image.bytes.size());
    if (h.format != ImageFormat::kPng) Fail(image.codec, "no PNG header");
    if (h.width != image.width || h.height != image.height)
      Fail(image.codec, "the PNG is " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                            ", expected " + std::to_string(image.width) + "x" +
                            std::to_string(image.height));
    if (!h.ok()) Fail(image.codec, h.error);
    cv::Mat bgr;
    const std::string error =
        DecodeStrictPng(image.bytes.data(), image.bytes.size(), ImageMode::kColour, &bgr);
    if (!error.empty()) Fail(image.codec, "corrupt PNG (" + error + ")");
    return bgr;
  }
  LosslessMethod m;
  if (!ParseLosslessName(image.codec, &m)) Fail(image.codec, "unknown codec");
  return DecodeWithMethod(image, m);
}

}  // namespace qs
