// The pieces relief's HTML pages share (regress's report.html, compare's compare.html): the
// page template share/report/page.html filled in, text escaped, data embedded in a <script>.
#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace relief {

// `s` safe in HTML and XML text and attribute values: & < > " ' escaped, and the control
// characters XML 1.0 forbids even escaped (all below 0x20 but tab, newline and return) made
// spaces.
std::string escapeHtml(std::string_view s);

// `text` with each {{name}} replaced by fields[name] (inserted as is: the caller escapes).
// A placeholder without a field is a std::logic_error. scripts/study_charts/page.py fills the
// same template the same way.
std::string fillTemplate(std::string_view text, const std::map<std::string, std::string>& fields);

// `data` as JSON for a <script> block: `<` only occurs inside JSON strings, where \u003c means
// the same, so no `</script>` or `<!--` can end the block early. Invalid UTF-8 is replaced
// rather than thrown over (the page must still be written).
std::string scriptSafeJson(const nlohmann::json& data);

}  // namespace relief
