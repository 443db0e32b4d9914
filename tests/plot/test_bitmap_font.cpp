// The built-in bitmap font (apps/plot/bitmap_font): every printable character has ink
// (space excepted), no two characters share a glyph, and characters outside ASCII fall back
// to '?'.
#include <gtest/gtest.h>

#include <map>

#include "plot/bitmap_font.h"

namespace sph::plot::font {
namespace {

int ink_count(const Glyph& g) {
  int n = 0;
  for (int row = 0; row < kGlyphHeight; ++row)
    for (int column = 0; column < kGlyphWidth; ++column) n += ink(g, column, row);
  return n;
}

TEST(BitmapFont, EveryPrintableCharacterButSpaceHasInk) {
  EXPECT_EQ(ink_count(glyph(' ')), 0);
  for (char c = '!'; c <= '~'; ++c) EXPECT_GT(ink_count(glyph(c)), 0) << "'" << c << "'";
}

TEST(BitmapFont, DistinctCharactersHaveDistinctGlyphs) {
  std::map<Glyph, char> seen;
  for (char c = kFirst; c <= kLast; ++c) {
    const auto [it, inserted] = seen.emplace(glyph(c), c);
    EXPECT_TRUE(inserted) << "'" << c << "' looks like '" << it->second << "'";
  }
  EXPECT_EQ(seen.size(), 95u);
}

TEST(BitmapFont, InkStaysInsideTheCellAndOutsideReadsBlank) {
  for (char c = kFirst; c <= kLast; ++c)
    for (std::uint8_t row : glyph(c)) EXPECT_LT(row, 1u << kGlyphWidth) << "'" << c << "'";
  EXPECT_FALSE(ink(glyph('#'), -1, 2));
  EXPECT_FALSE(ink(glyph('#'), kGlyphWidth, 2));
  EXPECT_FALSE(ink(glyph('#'), 1, kGlyphHeight));
}

TEST(BitmapFont, NonAsciiCharactersDrawAsQuestionMarks) {
  EXPECT_EQ(glyph('\n'), glyph('?'));
  EXPECT_EQ(glyph(static_cast<char>(127)), glyph('?'));
  EXPECT_EQ(glyph(static_cast<char>(0xC3)), glyph('?'));  // a UTF-8 lead byte
}

TEST(BitmapFont, TextWidthCountsOneBlankColumnBetweenCharacters) {
  EXPECT_EQ(text_width(""), 0);
  EXPECT_EQ(text_width("1"), kGlyphWidth);
  EXPECT_EQ(text_width("1e-3"), 4 * kGlyphWidth + 3);
}

}  // namespace
}  // namespace sph::plot::font
