// printable: what a message may echo from an input reaches the terminal as
// text, never as a control sequence.
#include <auvsurvey/core/format.hpp>
#include <gtest/gtest.h>

using namespace auvsurvey;

TEST(Printable, ControlCharactersBecomeEscapes) {
  EXPECT_EQ(printable("plain text, 1.5 m"), "plain text, 1.5 m");
  // ESC [ 2 J clears the screen; BEL rings; NUL and DEL too.
  EXPECT_EQ(printable(std::string("a\x1b[2Jb\x07") + '\0' + "\x7f"), "a\\x1b[2Jb\\x07\\x00\\x7f");
  EXPECT_EQ(printable("one\ntwo\r\tthree"), "one\\ntwo\\r\\tthree");
  // C1 controls as UTF-8 (U+009B is CSI), while other UTF-8 stays as it is.
  EXPECT_EQ(printable("x\xc2\x9b" "2Jy"), "x\\xc2\\x9b2Jy");
  EXPECT_EQ(printable("d\xc3\xa9p\xc3\xb4t \xc2\xb0"), "d\xc3\xa9p\xc3\xb4t \xc2\xb0");
  EXPECT_EQ(printable("tail \xc2"), "tail \xc2");
}
