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

TEST(TextTest, EscapingTwiceChangesNothing) {
  // readers escape the values they echo into an error, and the apps escape the whole line again:
  // the second pass must keep the first's \xNN as they are, and no pass leaves a NUL behind
  std::string bytes;
  for (int c = 0; c < 256; ++c) bytes += static_cast<char>(c);
  const std::string once = PrintableLine(bytes, 100000);
  EXPECT_EQ(once.find('\0'), std::string::npos);
  EXPECT_EQ(PrintableLine(once, 100000), once);
  EXPECT_EQ(PrintableLine(PrintableLine(std::string("0.5\0junk", 8))), "0.5\\x00junk");
  // and a cut value keeps its end, so that the rule after it is not lost
  const std::string cut = PrintableLine("1" + std::string(5000, '\0') + "end", 200);
  EXPECT_LE(cut.size(), 200u);
  EXPECT_EQ(cut.substr(cut.size() - 3), "end");
  EXPECT_EQ(PrintableLine(cut, 1000), cut);
}

}  // namespace
}  // namespace hrc
