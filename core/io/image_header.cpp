#include "core/io/image_header.h"

#include <array>
#include <cstring>

namespace qs {
namespace {

// A bounds-checked view: every read says whether it fitted, nothing reads past `size`.
struct Bytes {
  const std::uint8_t* data;
  std::size_t size;
  bool Has(std::size_t pos, std::size_t n) const { return pos <= size && n <= size - pos; }
  std::uint32_t Be32(std::size_t i) const {
    return (std::uint32_t{data[i]} << 24) | (std::uint32_t{data[i + 1]} << 16) |
           (std::uint32_t{data[i + 2]} << 8) | std::uint32_t{data[i + 3]};
  }
  std::uint32_t Be16(std::size_t i) const {
    return (std::uint32_t{data[i]} << 8) | std::uint32_t{data[i + 1]};
  }
  std::uint32_t Le32(std::size_t i) const {
    return (std::uint32_t{data[i + 3]} << 24) | (std::uint32_t{data[i + 2]} << 16) |
           (std::uint32_t{data[i + 1]} << 8) | std::uint32_t{data[i]};
  }
  std::uint32_t Le16(std::size_t i) const {
    return (std::uint32_t{data[i + 1]} << 8) | std::uint32_t{data[i]};
  }
  bool StartsWith(const char* magic, std::size_t n, std::size_t at = 0) const {
    return Has(at, n) && std::memcmp(data + at, magic, n) == 0;
  }
};

ImageHeader Fail(ImageHeader h, const std::string& error) {
  h.complete = false;
  h.error = error;
  return h;
}

// ---------------------------------------------------------------------------------------------
// PNG

std::uint32_t Crc32(const std::uint8_t* p, std::size_t n) {
  static const std::array<std::uint32_t, 256> kTable = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFU;
  for (std::size_t i = 0; i < n; ++i) c = kTable[(c ^ p[i]) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}

ImageHeader ParsePng(const Bytes& b) {
  ImageHeader h;
  h.format = ImageFormat::kPng;
  h.format_name = "PNG";
  constexpr std::size_t kSigBytes = 8;
  if (!b.Has(kSigBytes, 8 + 13 + 4)) return Fail(h, "truncated PNG header");
  if (b.Be32(8) != 13 || !b.StartsWith("IHDR", 4, 12)) return Fail(h, "the first PNG chunk is not a 13-byte IHDR");
  const std::uint32_t w = b.Be32(16), hh = b.Be32(20);
  h.bit_depth = b.data[24];
  const int colour = b.data[25];
  if (w == 0) return Fail(h, "zero width in the PNG header");
  if (hh == 0) return Fail(h, "zero height in the PNG header");
  if (w > 0x7FFFFFFFU || hh > 0x7FFFFFFFU)
    return Fail(h, "width or height beyond 2^31-1 (negative) in the PNG header");
  h.width = w;
  h.height = hh;
  const int d = h.bit_depth;
  bool depth_ok = false;
  switch (colour) {
    case 0:
      h.channels = 1;
      depth_ok = d == 1 || d == 2 || d == 4 || d == 8 || d == 16;
      break;
    case 2:
      h.channels = 3;
      depth_ok = d == 8 || d == 16;
      break;
    case 3:
      h.channels = 3;
      depth_ok = d == 1 || d == 2 || d == 4 || d == 8;
      break;
    case 4:
      h.channels = 2;
      depth_ok = d == 8 || d == 16;
      break;
    case 6:
      h.channels = 4;
      depth_ok = d == 8 || d == 16;
      break;
    default:
      return Fail(h, "unknown PNG colour type " + std::to_string(colour));
  }
  if (!depth_ok)
    return Fail(h, "bit depth " + std::to_string(d) + " is not valid for PNG colour type " +
                       std::to_string(colour));
  if (b.data[26] != 0 || b.data[27] != 0 || b.data[28] > 1)
    return Fail(h, "unknown PNG compression, filter or interlace method");
  // Walk every chunk: inside the file, CRC matching, IDAT present, IEND last.
  std::size_t pos = kSigBytes;
  bool idat = false;
  for (;;) {
    if (!b.Has(pos, 12)) return Fail(h, "truncated: the PNG ends before its IEND chunk");
    const std::uint32_t len = b.Be32(pos);
    if (len > 0x7FFFFFFFU) return Fail(h, "a PNG chunk length beyond 2^31-1");
    if (!b.Has(pos + 8, std::size_t{len} + 4))
      return Fail(h, "truncated: a PNG chunk runs past the end of the file");
    const std::uint8_t* type = b.data + pos + 4;
    for (int i = 0; i < 4; ++i) {
      const bool letter = (type[i] >= 'A' && type[i] <= 'Z') || (type[i] >= 'a' && type[i] <= 'z');
      if (!letter) return Fail(h, "a PNG chunk with an invalid type");
    }
    if (Crc32(type, std::size_t{len} + 4) != b.Be32(pos + 8 + len))
      return Fail(h, "corrupt: a PNG chunk CRC does not match (" +
                         std::string(reinterpret_cast<const char*>(type), 4) + ")");
    if (std::memcmp(type, "IHDR", 4) == 0 && pos != kSigBytes)
      return Fail(h, "a second IHDR chunk");
    if (std::memcmp(type, "IDAT", 4) == 0) idat = true;
    if (std::memcmp(type, "IEND", 4) == 0) {
      if (!idat) return Fail(h, "no IDAT chunk (no pixel data) in the PNG");
      break;
    }
    pos += 12 + std::size_t{len};
  }
  h.complete = true;
  return h;
}

// ---------------------------------------------------------------------------------------------
// JPEG

bool IsSof(int m) {
  return (m >= 0xC0 && m <= 0xCF) && m != 0xC4 && m != 0xC8 && m != 0xCC;
}

ImageHeader ParseJpeg(const Bytes& b, const JpegSegmentVisitor* visit) {
  ImageHeader h;
  h.format = ImageFormat::kJpeg;
  h.format_name = "JPEG";
  std::size_t pos = 2;
  bool sof = false;
  for (;;) {
    // A marker: 0xFF, any number of 0xFF fill bytes, then the code.
    if (!b.Has(pos, 1)) return Fail(h, "truncated: the JPEG ends before its EOI marker");
    if (b.data[pos] != 0xFF) return Fail(h, "corrupt: expected a JPEG marker");
    while (b.Has(pos, 1) && b.data[pos] == 0xFF) ++pos;
    if (!b.Has(pos, 1)) return Fail(h, "truncated: the JPEG ends before its EOI marker");
    const int m = b.data[pos++];
    if (m == 0xD9) {
      if (!sof) return Fail(h, "no frame header (SOF) in the JPEG");
      return Fail(h, "truncated: the JPEG has no scan (SOS) before EOI");
    }
    if (m == 0xD8 || m == 0x00) return Fail(h, "corrupt: an unexpected JPEG marker");
    if (m == 0x01 || (m >= 0xD0 && m <= 0xD7)) continue;  // standalone
    if (!b.Has(pos, 2)) return Fail(h, "truncated: a JPEG segment runs past the end of the file");
    const std::uint32_t len = b.Be16(pos);
    if (len < 2) return Fail(h, "corrupt: a JPEG segment shorter than its length field");
    if (!b.Has(pos, len)) return Fail(h, "truncated: a JPEG segment runs past the end of the file");
    if (visit != nullptr && *visit) (*visit)(m, b.data + pos + 2, std::size_t{len} - 2);
    if (IsSof(m)) {
      if (sof) return Fail(h, "a second JPEG frame header (SOF)");
      if (len < 8) return Fail(h, "corrupt: a JPEG frame header (SOF) too short");
      h.bit_depth = b.data[pos + 2];
      h.height = b.Be16(pos + 3);
      h.width = b.Be16(pos + 5);
      h.channels = b.data[pos + 7];
      if (len < 8 + 3 * static_cast<std::uint32_t>(h.channels))
        return Fail(h, "corrupt: a JPEG frame header (SOF) too short for its components");
      if (h.bit_depth < 2 || h.bit_depth > 16)
        return Fail(h, "JPEG sample precision " + std::to_string(h.bit_depth) + "; expected 8, 12 or 16");
      if (h.width == 0) return Fail(h, "zero width in the JPEG header");
      if (h.height == 0) return Fail(h, "zero height in the JPEG header (DNL is not supported)");
      if (h.channels != 1 && h.channels != 3 && h.channels != 4)
        return Fail(h, std::to_string(h.channels) + " components in the JPEG; expected 1, 3 or 4");
      sof = true;
    }
    pos += len;
    if (m != 0xDA) continue;
    if (!sof) return Fail(h, "corrupt: a JPEG scan (SOS) before the frame header (SOF)");
    // Entropy-coded data: up to the next marker that is neither stuffing (FF 00) nor a restart.
    for (;;) {
      if (!b.Has(pos, 2)) return Fail(h, "truncated: the JPEG ends inside its image data (no EOI)");
      if (b.data[pos] != 0xFF) {
        ++pos;
        continue;
      }
      const int next = b.data[pos + 1];
      if (next == 0x00 || (next >= 0xD0 && next <= 0xD7)) {
        pos += 2;
      } else if (next == 0xFF) {
        ++pos;  // fill byte
      } else {
        break;
      }
    }
    // pos is at 0xFF of a marker.
    if (b.data[pos + 1] == 0xD9) {
      h.complete = true;
      return h;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// PNM (P5, P6)

// Skips whitespace and '#' comments, then reads a decimal number; false when there is none.
bool PnmNumber(const Bytes& b, std::size_t* pos, std::uint64_t* value) {
  for (;;) {
    if (!b.Has(*pos, 1)) return false;
    const std::uint8_t c = b.data[*pos];
    if (c == '#') {
      while (b.Has(*pos, 1) && b.data[*pos] != '\n' && b.data[*pos] != '\r') ++*pos;
    } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f') {
      ++*pos;
    } else {
      break;
    }
  }
  std::uint64_t v = 0;
  std::size_t digits = 0;
  while (b.Has(*pos, 1) && b.data[*pos] >= '0' && b.data[*pos] <= '9') {
    if (v > (std::uint64_t{1} << 40)) return false;  // absurd; also keeps the product below in range
    v = v * 10 + (b.data[*pos] - '0');
    ++*pos;
    ++digits;
  }
  *value = v;
  return digits > 0;
}

ImageHeader ParsePnm(const Bytes& b) {
  ImageHeader h;
  h.format = ImageFormat::kPnm;
  h.format_name = "PNM";
  h.channels = b.data[1] == '5' ? 1 : 3;
  std::size_t pos = 2;
  std::uint64_t w = 0, hh = 0, maxval = 0;
  if (!PnmNumber(b, &pos, &w) || !PnmNumber(b, &pos, &hh) || !PnmNumber(b, &pos, &maxval))
    return Fail(h, "truncated or malformed PNM header (expected width, height and maxval)");
  if (w == 0) return Fail(h, "zero width in the PNM header");
  if (hh == 0) return Fail(h, "zero height in the PNM header");
  if (w > 0x7FFFFFFFU || hh > 0x7FFFFFFFU) return Fail(h, "width or height beyond 2^31-1 in the PNM header");
  h.width = static_cast<std::int64_t>(w);
  h.height = static_cast<std::int64_t>(hh);
  if (maxval == 0 || maxval > 65535) return Fail(h, "PNM maxval outside 1..65535");
  h.bit_depth = maxval > 255 ? 16 : 8;
  // Exactly one whitespace byte separates the header from the data.
  if (!b.Has(pos, 1)) return Fail(h, "truncated: the PNM has no pixel data");
  const std::uint8_t sep = b.data[pos];
  if (sep != ' ' && sep != '\t' && sep != '\n' && sep != '\r')
    return Fail(h, "malformed PNM header (no whitespace after maxval)");
  ++pos;
  const std::uint64_t need = w * hh * static_cast<std::uint64_t>(h.channels) * (h.bit_depth / 8);
  if (b.size - pos < need)
    return Fail(h, "truncated: the PNM holds " + std::to_string(b.size - pos) +
                       " bytes of pixel data, its header needs " + std::to_string(need));
  h.complete = true;
  return h;
}

// ---------------------------------------------------------------------------------------------
// BMP

ImageHeader ParseBmp(const Bytes& b) {
  ImageHeader h;
  h.format = ImageFormat::kBmp;
  h.format_name = "BMP";
  if (!b.Has(0, 18)) return Fail(h, "truncated BMP header");
  const std::uint32_t offset = b.Le32(10), dib = b.Le32(14);
  std::int64_t w = 0, hh = 0;
  std::uint32_t bpp = 0, compression = 0;
  if (dib == 12) {
    if (!b.Has(14, 12)) return Fail(h, "truncated BMP header");
    w = b.Le16(18);
    hh = b.Le16(20);
    bpp = b.Le16(24);
  } else if (dib >= 40 && dib <= 124) {
    if (!b.Has(14, 40)) return Fail(h, "truncated BMP header");
    w = static_cast<std::int32_t>(b.Le32(18));
    hh = static_cast<std::int32_t>(b.Le32(22));
    bpp = b.Le16(28);
    compression = b.Le32(30);
  } else {
    return Fail(h, "unknown BMP header size " + std::to_string(dib));
  }
  if (w == 0) return Fail(h, "zero width in the BMP header");
  if (hh == 0) return Fail(h, "zero height in the BMP header");
  if (w < 0) return Fail(h, "negative width in the BMP header");
  if (hh < -0x7FFFFFFF) return Fail(h, "height -2^31 in the BMP header");
  if (hh < 0) hh = -hh;  // top-down rows
  h.width = w;
  h.height = hh;
  h.channels = bpp == 32 ? 4 : 3;
  h.bit_depth = 8;
  if (bpp != 1 && bpp != 4 && bpp != 8 && bpp != 16 && bpp != 24 && bpp != 32)
    return Fail(h, std::to_string(bpp) + " bits per pixel in the BMP header");
  if (compression > 3) return Fail(h, "unsupported BMP compression " + std::to_string(compression));
  if (offset < 14 + dib || offset > b.size) return Fail(h, "truncated: the BMP pixel data offset is outside the file");
  if (compression == 0 || compression == 3) {
    const std::uint64_t row = (static_cast<std::uint64_t>(w) * bpp + 31) / 32 * 4;
    const std::uint64_t need = row * static_cast<std::uint64_t>(hh);
    if (b.size - offset < need)
      return Fail(h, "truncated: the BMP holds " + std::to_string(b.size - offset) +
                         " bytes of pixel data, its header needs " + std::to_string(need));
  }
  h.complete = true;
  return h;
}

ImageHeader Unsupported(const char* name) {
  ImageHeader h;
  h.format = ImageFormat::kUnsupported;
  h.format_name = name;
  h.error = std::string("a ") + name + " image, which is not supported; expected " + SupportedImageFormats();
  return h;
}

}  // namespace

ImageHeader WalkJpegSegments(const std::uint8_t* data, std::size_t size, const JpegSegmentVisitor& visit) {
  const Bytes b{data, data == nullptr ? 0 : size};
  if (!b.StartsWith("\xFF\xD8", 2)) {
    ImageHeader h;
    h.error = "not a JPEG (no SOI marker)";
    return h;
  }
  return ParseJpeg(b, &visit);
}

const char* SupportedImageFormats() { return "PNG, JPEG, PNM (P5/P6) or BMP"; }

ImageHeader ParseImageHeader(const std::uint8_t* data, std::size_t size) {
  const Bytes b{data, data == nullptr ? 0 : size};
  static const char kPngSig[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1A', '\n'};
  if (b.StartsWith(kPngSig, 8)) return ParsePng(b);
  if (b.StartsWith("\xFF\xD8", 2)) return ParseJpeg(b, nullptr);
  if (b.StartsWith("P5", 2) || b.StartsWith("P6", 2)) return ParsePnm(b);
  if (b.StartsWith("BM", 2)) return ParseBmp(b);
  if (b.StartsWith("II*\0", 4) || b.StartsWith("MM\0*", 4)) return Unsupported("TIFF");
  if (b.StartsWith("RIFF", 4) && b.StartsWith("WEBP", 4, 8)) return Unsupported("WebP");
  if (b.StartsWith("GIF87a", 6) || b.StartsWith("GIF89a", 6)) return Unsupported("GIF");
  if (b.StartsWith("\0\0\0\x0CjP  ", 8) || b.StartsWith("\xFF\x4F\xFF\x51", 4))
    return Unsupported("JPEG 2000");
  if (b.StartsWith("\x76\x2F\x31\x01", 4)) return Unsupported("OpenEXR");
  if (b.StartsWith("#?RADIANCE", 10) || b.StartsWith("#?RGBE", 6)) return Unsupported("Radiance HDR");
  if (b.StartsWith("Pf", 2) || b.StartsWith("PF", 2)) return Unsupported("PFM (float map)");
  if (b.Has(0, 2) && b.data[0] == 'P' && b.data[1] >= '1' && b.data[1] <= '7')
    return Unsupported("PNM (ASCII, bitmap or PAM)");
  ImageHeader h;
  h.error = b.size == 0 ? "an empty file; expected an image (" + std::string(SupportedImageFormats()) + ")"
                        : "not an image; expected " + std::string(SupportedImageFormats());
  return h;
}

}  // namespace qs
