#include "core/io/image_file.h"
#include "core/io/jpeg_quality.h"

// clang-format off
#include <cstdio>  // jpeglib.h needs FILE and size_t first
#include <jpeglib.h>
#include <png.h>
// clang-format on

#include <csetjmp>
#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "core/base/file_read.h"

namespace qs {
namespace {

// ---------------------------------------------------------------------------------------------
// JPEG through libjpeg(-turbo). Each phase that can longjmp is its own function holding only
// plain C objects, so no C++ destructor is ever skipped; the cv::Mat is made between phases.

// A garbage file of many tiny progressive scans would otherwise take seconds; libjpeg-turbo's
// own fuzzers use the same limit.
constexpr int kMaxJpegScans = 500;

struct JpegErrors {
  jpeg_error_mgr pub;
  jpeg_progress_mgr progress;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void JpegErrorExit(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegErrors*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}
void JpegEmitMessage(j_common_ptr cinfo, int level) {
  if (level < 0) JpegErrorExit(cinfo);  // a warning: corrupt data, premature end, ...
}
void JpegOutputMessage(j_common_ptr) {}  // never to stderr
void JpegProgress(j_common_ptr cinfo) {
  auto* d = reinterpret_cast<j_decompress_ptr>(cinfo);
  if (d->is_decompressor && d->input_scan_number > kMaxJpegScans) {
    auto* e = reinterpret_cast<JpegErrors*>(cinfo->err);
    std::snprintf(e->message, sizeof(e->message), "more than %d progressive scans", kMaxJpegScans);
    std::longjmp(e->jump, 2);
  }
}

bool JpegHeaderPhase(jpeg_decompress_struct* cinfo, JpegErrors* err, const std::uint8_t* data,
                     std::size_t size) {
  if (setjmp(err->jump) != 0) return false;
  jpeg_create_decompress(cinfo);
  err->progress.progress_monitor = JpegProgress;
  cinfo->progress = &err->progress;
  jpeg_mem_src(cinfo, data, static_cast<unsigned long>(size));
  jpeg_read_header(cinfo, TRUE);
  return true;
}

bool JpegDecodePhase(jpeg_decompress_struct* cinfo, JpegErrors* err, std::uint8_t* base,
                     std::size_t step) {
  if (setjmp(err->jump) != 0) return false;
  jpeg_start_decompress(cinfo);
  while (cinfo->output_scanline < cinfo->output_height) {
    JSAMPROW row = base + step * cinfo->output_scanline;
    jpeg_read_scanlines(cinfo, &row, 1);
  }
  jpeg_finish_decompress(cinfo);
  return true;
}

// Owns the decompressor so that it is destroyed on every path.
struct JpegDecoder {
  jpeg_decompress_struct cinfo;
  JpegErrors err;
  JpegDecoder() {
    std::memset(&cinfo, 0, sizeof(cinfo));
    std::memset(&err, 0, sizeof(err));
    cinfo.err = jpeg_std_error(&err.pub);
    err.pub.error_exit = JpegErrorExit;
    err.pub.emit_message = JpegEmitMessage;
    err.pub.output_message = JpegOutputMessage;
  }
  ~JpegDecoder() { jpeg_destroy_decompress(&cinfo); }
  JpegDecoder(const JpegDecoder&) = delete;
  JpegDecoder& operator=(const JpegDecoder&) = delete;
  // libjpeg's text, without its own "Corrupt JPEG data: " lead and capital (ours says corrupt).
  std::string Message() const {
    std::string m = err.message[0] != '\0' ? err.message : "unknown decoder error";
    const std::string lead = "Corrupt JPEG data: ";
    if (m.compare(0, lead.size(), lead) == 0) m.erase(0, lead.size());
    if (!m.empty() && m[0] >= 'A' && m[0] <= 'Z') m[0] = static_cast<char>(m[0] - 'A' + 'a');
    return m;
  }
};

// ---------------------------------------------------------------------------------------------
// PNG through libpng, the same way.

struct PngState {
  std::jmp_buf jump;
  char message[256];
  const std::uint8_t* data;
  std::size_t size;
  std::size_t pos;
};

void PngError(png_structp png, png_const_charp msg) {
  auto* s = static_cast<PngState*>(png_get_error_ptr(png));
  std::snprintf(s->message, sizeof(s->message), "%s", msg != nullptr ? msg : "libpng error");
  std::longjmp(s->jump, 1);
}
void PngWarning(png_structp png, png_const_charp msg) { PngError(png, msg); }  // strict
void PngRead(png_structp png, png_bytep out, png_size_t n) {
  auto* s = static_cast<PngState*>(png_get_io_ptr(png));
  if (n > s->size - s->pos) png_error(png, "the file ends early");
  std::memcpy(out, s->data + s->pos, n);
  s->pos += n;
}

struct PngInfo {
  png_uint_32 width, height;
  int channels, bit_depth;
};

bool PngHeaderPhase(png_structp png, png_infop info, PngState* s, ImageMode mode, PngInfo* out) {
  if (setjmp(s->jump) != 0) return false;
  png_set_read_fn(png, s, PngRead);
#if defined(PNG_SKIP_sRGB_CHECK_PROFILE) && defined(PNG_SET_OPTION_SUPPORTED)
  // The check warns on widespread, harmless ICC profiles; we do not use the profile at all.
  png_set_option(png, PNG_SKIP_sRGB_CHECK_PROFILE, PNG_OPTION_ON);
#endif
  png_read_info(png, info);
  const int colour = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  png_set_expand(png);  // palette -> RGB, grey < 8 bits -> 8, tRNS -> alpha
  const bool is_grey = (colour & PNG_COLOR_MASK_COLOR) == 0;
  if (depth == 16) {
    if (mode == ImageMode::kUnchanged)
      png_set_swap(png);  // host order for CV_16U (little-endian hosts)
    else
      png_set_strip_16(png);
  }
  switch (mode) {
    case ImageMode::kColour:
      if (is_grey) png_set_gray_to_rgb(png);
      png_set_strip_alpha(png);
      png_set_bgr(png);
      break;
    case ImageMode::kGrey:
      // OpenCV's weights (0.299, 0.587, 0.114), no warning on colour pixels.
      if (!is_grey) png_set_rgb_to_gray_fixed(png, 1, 29900, 58700);
      png_set_strip_alpha(png);
      break;
    case ImageMode::kUnchanged:
      if (is_grey && ((colour & PNG_COLOR_MASK_ALPHA) != 0 || png_get_valid(png, info, PNG_INFO_tRNS)))
        png_set_gray_to_rgb(png);
      png_set_bgr(png);
      break;
  }
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  out->width = png_get_image_width(png, info);
  out->height = png_get_image_height(png, info);
  out->channels = png_get_channels(png, info);
  out->bit_depth = png_get_bit_depth(png, info);
  return true;
}

bool PngDecodePhase(png_structp png, png_infop info, PngState* s, png_bytepp rows) {
  if (setjmp(s->jump) != 0) return false;
  png_read_image(png, rows);
  png_read_end(png, info);  // the chunks after the image, their CRCs and IEND
  return true;
}

struct PngDecoder {
  PngState state;
  png_structp png = nullptr;
  png_infop info = nullptr;
  PngDecoder(const std::uint8_t* data, std::size_t size) {
    std::memset(&state, 0, sizeof(state));
    state.data = data;
    state.size = size;
    png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &state, PngError, PngWarning);
    if (png != nullptr) info = png_create_info_struct(png);
  }
  ~PngDecoder() {
    if (png != nullptr) png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr);
  }
  PngDecoder(const PngDecoder&) = delete;
  PngDecoder& operator=(const PngDecoder&) = delete;
};

std::string WithName(const std::string& name, const std::string& reason) {
  return name.empty() ? reason : name + ": " + reason;
}

}  // namespace

std::string DecodeStrictJpeg(const std::uint8_t* data, std::size_t size, ImageMode mode,
                             int expect_width, int expect_height, cv::Mat* out) {
  if (data == nullptr || size < 4 || data[0] != 0xFF || data[1] != 0xD8)
    return "no JPEG start-of-image marker";
  if (size > std::numeric_limits<unsigned long>::max()) return "too large";
  JpegDecoder d;
  if (!JpegHeaderPhase(&d.cinfo, &d.err, data, size)) return d.Message();
  const unsigned w = d.cinfo.image_width, h = d.cinfo.image_height;
  if (expect_width > 0 && expect_height > 0 &&
      (w != static_cast<unsigned>(expect_width) || h != static_cast<unsigned>(expect_height)))
    return "the JPEG is " + std::to_string(w) + "x" + std::to_string(h) + ", expected " +
           std::to_string(expect_width) + "x" + std::to_string(expect_height);
  const J_COLOR_SPACE cs = d.cinfo.jpeg_color_space;
  if (cs != JCS_GRAYSCALE && cs != JCS_YCbCr && cs != JCS_RGB)
    return "unsupported JPEG colour space (CMYK or YCCK)";
  if (out == nullptr) return {};
  const bool grey = mode == ImageMode::kGrey || (mode == ImageMode::kUnchanged && cs == JCS_GRAYSCALE);
  d.cinfo.out_color_space = grey ? JCS_GRAYSCALE : JCS_EXT_BGR;
  out->create(static_cast<int>(h), static_cast<int>(w), grey ? CV_8UC1 : CV_8UC3);
  if (!JpegDecodePhase(&d.cinfo, &d.err, out->data, out->step[0])) {
    out->release();
    return d.Message();
  }
  return {};
}

std::string DecodeStrictPng(const std::uint8_t* data, std::size_t size, ImageMode mode,
                            cv::Mat* out) {
  PngDecoder d(data, size);
  if (d.png == nullptr || d.info == nullptr) return "libpng could not start (out of memory)";
  PngInfo info{};
  if (!PngHeaderPhase(d.png, d.info, &d.state, mode, &info)) return d.state.message;
  if (info.channels < 1 || info.channels > 4 || (info.bit_depth != 8 && info.bit_depth != 16))
    return "unexpected PNG layout after conversion";
  const int depth = info.bit_depth == 16 ? CV_16U : CV_8U;
  cv::Mat m(static_cast<int>(info.height), static_cast<int>(info.width),
            CV_MAKETYPE(depth, info.channels));
  std::vector<png_bytep> rows(info.height);
  for (png_uint_32 y = 0; y < info.height; ++y) rows[y] = m.ptr(static_cast<int>(y));
  if (!PngDecodePhase(d.png, d.info, &d.state, rows.data())) return d.state.message;
  if (out != nullptr) *out = m;
  return {};
}

std::string CheckImageBudget(const ImageHeader& header, const ImageBudget& budget) {
  const std::string size = std::to_string(header.width) + "x" + std::to_string(header.height) + " px";
  if (header.width > budget.max_side || header.height > budget.max_side)
    return size + " exceeds the budget of " + std::to_string(budget.max_side) + " px a side";
  if (header.width * header.height > budget.max_pixels)
    return size + " exceeds the budget of " + std::to_string(budget.max_pixels) + " px";
  return {};
}

cv::Mat DecodeImageBytes(const std::uint8_t* data, std::size_t size, ImageMode mode,
                         const std::string& name, const ImageBudget& budget) {
  if (size > budget.max_file_bytes || size > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw ImageError(WithName(name, std::to_string(size) + " bytes exceeds the budget of " +
                                        std::to_string(budget.max_file_bytes) + " bytes"));
  const ImageHeader header = ParseImageHeader(data, size);
  if (!header.ok()) throw ImageError(WithName(name, header.error));
  const std::string over = CheckImageBudget(header, budget);
  if (!over.empty()) throw ImageError(WithName(name, over));
  cv::Mat image;
  std::string error;
  switch (header.format) {
    case ImageFormat::kJpeg:
      error = DecodeStrictJpeg(data, size, mode, 0, 0, &image);
      if (!error.empty()) error = "corrupt JPEG (" + error + ")";
      break;
    case ImageFormat::kPng:
      error = DecodeStrictPng(data, size, mode, &image);
      if (!error.empty()) error = "corrupt PNG (" + error + ")";
      break;
    case ImageFormat::kPnm:
    case ImageFormat::kBmp: {
      const int flags = mode == ImageMode::kColour ? cv::IMREAD_COLOR
                        : mode == ImageMode::kGrey ? cv::IMREAD_GRAYSCALE
                                                   : cv::IMREAD_UNCHANGED;
      try {
        const cv::Mat bytes(1, static_cast<int>(size), CV_8UC1, const_cast<std::uint8_t*>(data));
        image = cv::imdecode(bytes, flags);
      } catch (const cv::Exception&) {
        image.release();
      }
      if (image.empty()) error = "cannot decode the " + header.format_name + " image";
      break;
    }
    case ImageFormat::kUnknown:
    case ImageFormat::kUnsupported:
      error = "not a supported image";
      break;
  }
  if (!error.empty()) throw ImageError(WithName(name, error));
  if (image.cols != header.width || image.rows != header.height)
    throw ImageError(WithName(name, "decoded to a size other than its header's"));
  return image;
}

ImageFile ReadImageFile(const std::string& path, ImageMode mode, const std::string& what,
                        const ImageBudget& budget) {
  const std::string bytes = ReadInputFile(path, budget.max_file_bytes, what);
  const std::string name = (what.empty() ? std::string() : what + " ") + path;
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  ImageFile out;
  out.image = DecodeImageBytes(data, bytes.size(), mode, name, budget);
  out.jpeg_quality = EstimateJpegQuality(data, bytes.size()).value_or(0);  // 0: not a JPEG
  return out;
}

cv::Mat ReadImage(const std::string& path, ImageMode mode, const std::string& what,
                  const ImageBudget& budget) {
  return ReadImageFile(path, mode, what, budget).image;
}

}  // namespace qs
