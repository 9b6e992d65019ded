// The markup escaper of the KML, SVG and HTML writers (io/include/imunav/io/xml_escape.hpp).
#include <imunav/io/xml_escape.hpp>

#include <gtest/gtest.h>

#include <string>

using imunav::io::xml_escape;

TEST(XmlEscape, ReplacesTheFivePredefinedEntities) {
  EXPECT_EQ(xml_escape("a & b < c > d \"e\" 'f'"), "a &amp; b &lt; c &gt; d &quot;e&quot; &apos;f&apos;");
  EXPECT_EQ(xml_escape("<<&&>>"), "&lt;&lt;&amp;&amp;&gt;&gt;");
}

TEST(XmlEscape, KeepsEverythingElse) {
  EXPECT_EQ(xml_escape(""), "");
  EXPECT_EQ(xml_escape("plain text, 1.5 m/s^2 (x; y)"), "plain text, 1.5 m/s^2 (x; y)");
  const std::string utf8 = "\xc2\xb5T \xce\xb1";  // "uT alpha" with a micro sign and an alpha
  EXPECT_EQ(xml_escape(utf8), utf8);
  EXPECT_EQ(xml_escape(std::string("a\0b", 3)), std::string("a\0b", 3));
  EXPECT_EQ(xml_escape("tab\tnew\nline"), "tab\tnew\nline");
}

TEST(XmlEscape, AnEscapedStringIsEscapedAgainNotDecoded) {
  EXPECT_EQ(xml_escape("&amp;"), "&amp;amp;");
}
