// The HTML helpers report.html and compare.html share.
#include "core/html.h"

#include <gtest/gtest.h>

namespace relief {

TEST(Html, EscapeHtmlEscapesMarkupAndDropsForbiddenControlCharacters) {
  EXPECT_EQ(escapeHtml("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  // XML 1.0 allows tab, newline and return; other control characters become spaces.
  EXPECT_EQ(escapeHtml(std::string("x\ty\nz\r\x01\x1f", 8)), "x\ty\nz\r  ");
  EXPECT_EQ(escapeHtml("plain"), "plain");
}

TEST(Html, ScriptSafeJsonCannotCloseItsScriptBlock) {
  const nlohmann::json data = {{"note", "</script><!-- x"}, {"n", 1}};
  const std::string text = scriptSafeJson(data);
  EXPECT_EQ(text.find('<'), std::string::npos) << text;
  EXPECT_EQ(nlohmann::json::parse(text), data);  // the same data once parsed
}

}  // namespace relief
