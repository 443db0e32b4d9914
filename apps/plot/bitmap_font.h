// A tiny built-in bitmap font for plot text: one 5 x 8 glyph per printable ASCII character
// (32..126), so a plot needs no font files or font library. Rows 0..6 hold capitals and
// digits (row 6 is the baseline); row 7 holds the descenders of g, j, p, q, y and commas.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace sph::plot::font {

inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 8;
inline constexpr int kAdvance = kGlyphWidth + 1;  // one blank column between characters
inline constexpr char kFirst = 32;
inline constexpr char kLast = 126;

// One bit per pixel, top row first; bit (kGlyphWidth - 1 - column) is column `column`.
using Glyph = std::array<std::uint8_t, kGlyphHeight>;

// The glyph of `c`; characters outside 32..126 draw as '?', so bad text stays visible.
const Glyph& glyph(char c);
bool ink(const Glyph& g, int column, int row);
// Width in pixels of `text` at scale 1 (no trailing blank column).
int text_width(std::string_view text);

}  // namespace sph::plot::font
