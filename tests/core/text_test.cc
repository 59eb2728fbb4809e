// qtune::Printable, which every reader uses to echo text from its input in a one-line message.
#include <gtest/gtest.h>

#include <string>

#include "qtune/core/text.h"

namespace qtune {
namespace {

TEST(Printable, EscapesControlCharacters) {
  EXPECT_EQ(Printable("kp_o"), "kp_o");
  EXPECT_EQ(Printable("a\nb\tc\rd"), "a\\nb\\tc\\rd");
  EXPECT_EQ(Printable(std::string("\x1b[2J\x7f\0z", 7)), "\\x1b[2J\\x7f\\x00z");
  EXPECT_EQ(Printable(""), "");
}

TEST(Printable, CutsLongTextBetweenUtf8Sequences) {
  EXPECT_EQ(Printable(std::string(60, 'x')), std::string(60, 'x'));
  EXPECT_EQ(Printable(std::string(61, 'x')), std::string(60, 'x') + "...");
  EXPECT_EQ(Printable("abcdef", 3), "abc...");
  // "é" is two bytes: a cut after byte 4 would split the second one, so the cut is after byte 3.
  EXPECT_EQ(Printable("aéé", 4), "aé...");
  EXPECT_EQ(Printable("aéé", 3), "aé...");
  EXPECT_EQ(Printable("aéé", 2), "a...");
}

}  // namespace
}  // namespace qtune
