// PNG through libpng (classic API: it keeps 16-bit samples and applies no
// gamma), Netpbm by hand.
#include "opd/image_reader.h"

#include <png.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace opd {

namespace {

constexpr long kMaxPixels = 1L << 26;
constexpr long kMaxSide = 65536;

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
  throw std::invalid_argument(path + ": " + reason);
}

std::vector<unsigned char> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("cannot open the image file (") + std::strerror(errno) + ")");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(path, "read error");
  return bytes;
}

void check_size(const std::string& path, long width, long height) {
  if (width < 1 || height < 1)
    fail(path, "bad dimensions " + std::to_string(width) + " x " + std::to_string(height) + " (must be at least 1 x 1)");
  if (width > kMaxSide || height > kMaxSide || width * height > kMaxPixels)
    fail(path, "image too large: " + std::to_string(width) + " x " + std::to_string(height) +
                   " (at most 65536 per side and 2^26 pixels)");
}

// Samples of one decoded image: `channels` (1 grey, 2 grey+alpha, 3 RGB, 4 RGBA)
// per pixel, row-major, top row first, each in 0..maxval.
struct Samples {
  int width = 0, height = 0, channels = 0;
  double maxval = 0;
  std::vector<unsigned> sample;
};

GrayImage to_gray(const std::string& path, const Samples& s, const std::string& channel) {
  const bool colour = s.channels >= 3, alpha = s.channels == 2 || s.channels == 4;
  int pick = -1;  // -1: luma
  if (channel == "luma") pick = -1;
  else if (channel == "r") pick = 0;
  else if (channel == "g") pick = colour ? 1 : 0;
  else if (channel == "b") pick = colour ? 2 : 0;
  else if (channel == "a") pick = alpha ? s.channels - 1 : -2;
  else fail(path, "unknown channel \"" + channel + "\" (luma, r, g, b or a)");
  if (!colour && pick == 0) pick = 0;
  GrayImage g;
  g.width = s.width;
  g.height = s.height;
  const std::size_t n = std::size_t(s.width) * s.height;
  g.value.resize(n);
  const double scale = 1.0 / s.maxval;
  for (std::size_t k = 0; k < n; ++k) {
    const unsigned* p = s.sample.data() + k * s.channels;
    double v;
    if (pick == -2) v = 1;
    else if (pick >= 0) v = p[pick] * scale;
    else if (colour) v = (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) * scale;
    else v = p[0] * scale;
    g.value[k] = v;
  }
  return g;
}

// ---- PNG ----

struct PngSource {
  const std::vector<unsigned char>* bytes;
  std::size_t at;
  char message[256];
  std::jmp_buf jump;
};

void png_fail(png_structp png, png_const_charp message) {
  auto* src = static_cast<PngSource*>(png_get_error_ptr(png));
  std::snprintf(src->message, sizeof src->message, "%s", message);
  std::longjmp(src->jump, 1);
}

void png_warn(png_structp, png_const_charp) {}

void png_read_memory(png_structp png, png_bytep out, png_size_t count) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (src->at + count > src->bytes->size()) png_error(png, "truncated file (unexpected end of the PNG data)");
  std::memcpy(out, src->bytes->data() + src->at, count);
  src->at += count;
}

// Decodes into `s` (sized before any jump can happen); returns false with
// src.message set on a libpng error.
bool decode_png_into(PngSource& src, Samples& s, std::vector<unsigned char>& pixels, std::vector<png_bytep>& rows,
                     std::string& size_error, const std::string& path) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &src, png_fail, png_warn);
  if (!png) {
    std::snprintf(src.message, sizeof src.message, "out of memory");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    std::snprintf(src.message, sizeof src.message, "out of memory");
    return false;
  }
  if (setjmp(src.jump)) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &src, png_read_memory);
  png_set_user_limits(png, kMaxSide, kMaxSide);
  png_read_info(png, info);
  png_set_expand(png);  // palette -> RGB, grey < 8 bits -> 8, tRNS -> alpha
  png_read_update_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info), height = png_get_image_height(png, info);
  const int depth = png_get_bit_depth(png, info), channels = png_get_channels(png, info);
  if (long(width) * long(height) > kMaxPixels) {
    size_error = "image too large: " + std::to_string(width) + " x " + std::to_string(height) + " (at most 2^26 pixels)";
    png_destroy_read_struct(&png, &info, nullptr);
    return true;
  }
  const std::size_t rowbytes = png_get_rowbytes(png, info);
  // Deflate expands at most 1032:1: more pixel bytes than the file can hold is
  // a lie of the header, found before the allocation (a 100-byte file may not
  // claim 8192 x 8192 pixels).
  if (double(rowbytes) * height > 1032.0 * double(src.bytes->size()) + 65536) {
    size_error = "truncated file: " + std::to_string(width) + " x " + std::to_string(height) +
                 " pixels cannot be in " + std::to_string(src.bytes->size()) + " bytes";
    png_destroy_read_struct(&png, &info, nullptr);
    return true;
  }
  pixels.resize(rowbytes * height);
  rows.resize(height);
  for (png_uint_32 j = 0; j < height; ++j) rows[j] = pixels.data() + j * rowbytes;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  s.width = int(width);
  s.height = int(height);
  s.channels = channels;
  s.maxval = depth == 16 ? 65535.0 : 255.0;
  (void)path;
  return true;
}

Samples decode_png(const std::string& path, const std::vector<unsigned char>& bytes) {
  PngSource src{&bytes, 0, {0}, {}};
  Samples s;
  std::vector<unsigned char> pixels;
  std::vector<png_bytep> rows;
  std::string size_error;
  if (!decode_png_into(src, s, pixels, rows, size_error, path)) fail(path, std::string("bad PNG: ") + src.message);
  if (!size_error.empty()) fail(path, size_error);
  check_size(path, s.width, s.height);
  const std::size_t n = std::size_t(s.width) * s.height * s.channels;
  s.sample.resize(n);
  const bool wide = s.maxval > 255;
  const std::size_t rowbytes = pixels.size() / s.height;
  for (int j = 0; j < s.height; ++j) {
    const unsigned char* row = pixels.data() + j * rowbytes;
    unsigned* out = s.sample.data() + std::size_t(j) * s.width * s.channels;
    for (int k = 0; k < s.width * s.channels; ++k)
      out[k] = wide ? (unsigned(row[2 * k]) << 8 | row[2 * k + 1]) : row[k];
  }
  return s;
}

// ---- Netpbm ----

class PnmHeader {
 public:
  PnmHeader(const std::string& path, const std::vector<unsigned char>& b) : path_(path), b_(b) {}
  void skip_space_and_comments() {
    while (at_ < b_.size()) {
      if (b_[at_] == '#') {
        while (at_ < b_.size() && b_[at_] != '\n' && b_[at_] != '\r') ++at_;
      } else if (std::isspace(b_[at_])) {
        ++at_;
      } else {
        break;
      }
    }
  }
  long number(const char* what) {
    skip_space_and_comments();
    if (at_ >= b_.size()) fail(path_, std::string("truncated file (expected ") + what + ")");
    if (!std::isdigit(b_[at_]))
      fail(path_, std::string("expected ") + what + " (a non-negative integer), got '" + char(b_[at_]) + "'");
    long v = 0;
    while (at_ < b_.size() && std::isdigit(b_[at_])) {
      v = v * 10 + (b_[at_++] - '0');
      if (v > 1L << 40) fail(path_, std::string(what) + " is too large");
    }
    return v;
  }
  std::size_t& at() { return at_; }

 private:
  const std::string& path_;
  const std::vector<unsigned char>& b_;
  std::size_t at_ = 2;
};

Samples decode_pnm(const std::string& path, const std::vector<unsigned char>& bytes) {
  const char kind = char(bytes[1]);
  const bool ascii = kind == '2' || kind == '3';
  Samples s;
  s.channels = kind == '3' || kind == '6' ? 3 : 1;
  PnmHeader h(path, bytes);
  const long width = h.number("the width"), height = h.number("the height");
  check_size(path, width, height);
  const long maxval = h.number("the maximum value");
  if (maxval < 1 || maxval > 65535) fail(path, "maximum value " + std::to_string(maxval) + " outside 1..65535");
  s.width = int(width);
  s.height = int(height);
  s.maxval = double(maxval);
  const std::size_t n = std::size_t(width) * height * s.channels;
  if (ascii) {
    s.sample.reserve(std::min<std::size_t>(n, bytes.size()));
    for (std::size_t k = 0; k < n; ++k) {
      h.skip_space_and_comments();
      if (h.at() >= bytes.size())
        fail(path, "truncated file: " + std::to_string(k) + " of " + std::to_string(n) + " samples");
      const long v = h.number("a sample");
      if (v > maxval) fail(path, "sample " + std::to_string(k + 1) + " is " + std::to_string(v) + ", above the maximum " + std::to_string(maxval));
      s.sample.push_back(unsigned(v));
    }
  } else {
    std::size_t& at = h.at();
    if (at >= bytes.size() || !std::isspace(bytes[at])) fail(path, "truncated file (no pixel data after the header)");
    ++at;  // exactly one whitespace byte after maxval
    const int per = maxval > 255 ? 2 : 1;
    const std::size_t need = n * per;
    if (bytes.size() - at < need)
      fail(path, "truncated file: " + std::to_string(bytes.size() - at) + " bytes of pixel data, " +
                     std::to_string(need) + " expected for " + std::to_string(width) + " x " +
                     std::to_string(height) + (s.channels == 3 ? " RGB" : " grey") + " samples of " +
                     std::to_string(per) + " byte" + (per == 2 ? "s" : ""));
    s.sample.resize(n);
    const unsigned char* p = bytes.data() + at;
    for (std::size_t k = 0; k < n; ++k) {
      const unsigned v = per == 2 ? (unsigned(p[2 * k]) << 8 | p[2 * k + 1]) : p[k];
      if (v > unsigned(maxval))
        fail(path, "sample " + std::to_string(k + 1) + " is " + std::to_string(v) + ", above the maximum " + std::to_string(maxval));
      s.sample[k] = v;
    }
  }
  return s;
}

Samples decode(const std::string& path) {
  const std::vector<unsigned char> bytes = read_bytes(path);
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), kPng, 8) == 0) return decode_png(path, bytes);
  if (bytes.size() >= 2 && bytes[0] == 'P' && (bytes[1] == '2' || bytes[1] == '3' || bytes[1] == '5' || bytes[1] == '6'))
    return decode_pnm(path, bytes);
  if (bytes.empty()) fail(path, "empty file (not an image)");
  fail(path, "unknown image format (wrong magic: not PNG, nor PGM P2/P5, nor PPM P3/P6)");
}

}  // namespace

GrayImage read_image(const std::string& path, const std::string& channel) {
  return to_gray(path, decode(path), channel);
}

std::pair<int, int> image_size(const std::string& path) {
  const Samples s = decode(path);
  return {s.width, s.height};
}

void write_png_gray8(const std::string& path, int width, int height, const std::vector<double>& value) {
  if (width < 1 || height < 1 || value.size() != std::size_t(width) * height)
    throw std::invalid_argument(path + ": cannot write a " + std::to_string(width) + " x " + std::to_string(height) +
                                " image from " + std::to_string(value.size()) + " values");
  std::vector<unsigned char> pixels(value.size());
  for (std::size_t k = 0; k < value.size(); ++k) {
    const double v = std::isnan(value[k]) ? 0.0 : std::clamp(value[k], 0.0, 1.0);
    pixels[k] = static_cast<unsigned char>(std::lround(v * 255));
  }
  const std::string tmp = path + ".tmp";
  std::FILE* file = std::fopen(tmp.c_str(), "wb");
  if (!file) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = png_uint_32(width);
  image.height = png_uint_32(height);
  image.format = PNG_FORMAT_GRAY;
  const int ok = png_image_write_to_stdio(&image, file, 0, pixels.data(), width, nullptr);
  const bool closed = std::fclose(file) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write the PNG (" + (ok ? std::strerror(errno) : image.message) + ")");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  }
}

}  // namespace opd
