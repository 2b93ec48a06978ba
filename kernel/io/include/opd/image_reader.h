// Reading and writing the images that become fields (image_field.h).
//
// Formats, chosen by the file's first bytes (not its name):
// - PNG (libpng): grey, grey + alpha, RGB, RGBA, palette; 1, 2, 4, 8 or 16
//   bits per sample (palette and sub-byte grey are expanded to 8 bits).
// - Netpbm PGM / PPM: P2 (ASCII grey), P5 (binary grey), P3 (ASCII RGB),
//   P6 (binary RGB); maxval 1..65535 (binary: one byte per sample up to 255,
//   two bytes big-endian above); '#' comments in the header.
// Values are scaled to [0, 1] by the format's maximum sample (2^depth - 1 for
// PNG, maxval for Netpbm), so an 8-bit and a 16-bit file of one picture give
// the same values (up to the 8-bit rounding). No gamma or colour-space
// conversion is applied: values are the stored (encoded) intensities.
// Channel: "luma" (the default) is the Rec. 709 luma 0.2126 R + 0.7152 G +
// 0.0722 B of the stored values, the grey itself for a grey image; "r", "g",
// "b" pick a colour channel (a grey image's grey for each), "a" the alpha
// (1 where the file has none). Alpha is otherwise ignored.
// Errors (std::invalid_argument, "FILE: reason"): missing or unreadable file,
// unknown magic, truncated data (also a PNG header claiming more pixels
// than its bytes can deflate to), bad or zero dimensions, more than 2^26
// pixels (8192 x 8192) or a side above 65536, maxval outside 1..65535, a sample above
// maxval, an unknown channel, libpng's own errors (CRC, bad chunks...).
#pragma once

#include <string>
#include <vector>

#include "opd/image_field.h"

namespace opd {

// The image at `path` as values in [0, 1], row 0 the first row of the file.
GrayImage read_image(const std::string& path, const std::string& channel = "luma");

// Width and height of the image at `path` (reads the whole file; same errors).
std::pair<int, int> image_size(const std::string& path);

// Writes an 8-bit grey PNG: value[j * width + i] in [0, 1] (clamped; NaN is
// written as 0), row 0 first, rounded to the nearest of 0..255. Written to
// PATH.tmp, then renamed, so a failed write leaves no half file. Throws
// std::runtime_error naming the file if it cannot be written, and
// std::invalid_argument if value.size() != width * height or a side is < 1.
void write_png_gray8(const std::string& path, int width, int height, const std::vector<double>& value);

}  // namespace opd
