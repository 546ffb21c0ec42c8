#include "hrc/base/text.h"

#include <gtest/gtest.h>

#include <string>

namespace hrc {
namespace {

TEST(TextTest, PrintableTextIsKept) {
  EXPECT_EQ(PrintableLine("key 'ssm.v_human' expects a number"),
            "key 'ssm.v_human' expects a number");
  EXPECT_EQ(PrintableLine("Überstunden in Zürich"), "Überstunden in Zürich");  // UTF-8 kept
}

TEST(TextTest, ControlAndInvalidBytesAreEscaped) {
  EXPECT_EQ(PrintableLine(std::string("a\nb\tc\0d", 7)), "a\\x0ab\\x09c\\x00d");
  EXPECT_EQ(PrintableLine("\x7f"), "\\x7f");
  EXPECT_EQ(PrintableLine("\xff\xfe"), "\\xff\\xfe");
  EXPECT_EQ(PrintableLine("\xc3"), "\\xc3");                    // a cut sequence
  EXPECT_EQ(PrintableLine("\xc0\xaf"), "\\xc0\\xaf");           // an overlong '/'
  EXPECT_EQ(PrintableLine("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
}

TEST(TextTest, LongTextKeepsItsStartAndEnd) {
  const std::string text = "file.yaml: key '" + std::string(100000, 'x') + "' expects a number";
  const std::string line = PrintableLine(text, 400);
  EXPECT_LE(line.size(), 400u);
  EXPECT_EQ(line.rfind("file.yaml: key 'xxx", 0), 0u) << line;
  EXPECT_NE(line.find("' expects a number"), std::string::npos) << line;
  EXPECT_NE(line.find(" bytes cut] ... "), std::string::npos) << line;
  // never inside a UTF-8 sequence
  std::string wide;
  for (int i = 0; i < 1000; ++i) wide += "ü";
  const std::string cut = PrintableLine(wide, 300);
  EXPECT_EQ(PrintableLine(cut, 100000), cut);  // still valid UTF-8: nothing escaped
}

}  // namespace
}  // namespace hrc
