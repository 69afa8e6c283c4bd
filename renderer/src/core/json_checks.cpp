#include "core/json_checks.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace relief {

using nlohmann::json;

void checkJsonDepth(const std::string& text, const std::string& file) {
  int depth = 0;
  size_t line = 1;
  bool inString = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (inString) {
      if (c == '\\')
        ++i;  // the escaped character cannot end the string
      else if (c == '"')
        inString = false;
      continue;
    }
    if (c == '"') {
      inString = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        throw InputError(file + ":" + std::to_string(line) + ": JSON nested deeper than " +
                         std::to_string(kMaxJsonDepth) + " levels (arrays and objects)");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

json parseJsonText(const std::string& text, const std::string& path) {
  checkJsonDepth(text, path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // Turn the byte offset into a line and column a person can go to.
    size_t line = 1, col = 1;
    for (size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string what = e.what();
    const auto pos = what.find("syntax error");
    throw InputError(path + ":" + std::to_string(line) + ":" + std::to_string(col) +
                     ": invalid JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
  } catch (const json::exception& e) {
    // e.g. a number too large for a double (1e999): nlohmann gives no position, so find the
    // quoted token and show its line.
    std::string what = e.what();
    const auto q1 = what.find('\''), q2 = what.rfind('\'');
    if (q1 != std::string::npos && q2 > q1) {
      const std::string token = what.substr(q1 + 1, q2 - q1 - 1);
      const auto at = text.find(token);
      if (!token.empty() && at != std::string::npos) {
        const size_t line = 1 + size_t(std::count(text.begin(), text.begin() + long(at), '\n'));
        const size_t begin =
            text.rfind('\n', at) == std::string::npos ? 0 : text.rfind('\n', at) + 1;
        std::string shown = text.substr(begin, text.find('\n', at) - begin);
        shown.erase(0, shown.find_first_not_of(" \t"));
        if (shown.size() > 80) shown = shown.substr(0, 80) + "…";
        throw InputError(path + ":" + std::to_string(line) + ": invalid JSON: " + what +
                         " in: " + shown);
      }
    }
    throw InputError(path + ": invalid JSON: " + what);
  }
}

json parseJsonFileChecked(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseJsonText(ss.str(), file);
}

std::string quoteJson(const json& value, size_t maxChars) {
  std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() <= maxChars) return text;
  size_t cut = maxChars;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;  // UTF-8
  return text.substr(0, cut) + "… (" + std::to_string(text.size()) + " characters)";
}

namespace {

size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string nearestKey(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  size_t bestDistance = SIZE_MAX;
  for (const auto& k : known) {
    const size_t d = editDistance(key, k);
    if (d < bestDistance) {
      bestDistance = d;
      best = k;
    }
  }
  return best;
}

void warnUnknownKeys(const json& object, const std::vector<std::string>& known,
                     const std::string& where) {
  if (!object.is_object()) return;
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (it.key() == "comment" || std::find(known.begin(), known.end(), it.key()) != known.end())
      continue;
    const std::string suggestion = nearestKey(it.key(), known);
    const std::string shown = it.key().size() > 80 ? it.key().substr(0, 80) + "…" : it.key();
    warnOnce(where + ": unknown key '" + shown + "'" +
             (suggestion.empty() ? "" : " (did you mean '" + suggestion + "'?)"));
  }
}

int64_t checkedInteger(const json& value, int64_t lo, int64_t hi, const std::string& where) {
  const auto range = " is out of range (" + std::to_string(lo) + ".." + std::to_string(hi) + ")";
  if (value.is_number_unsigned()) {
    const uint64_t u = value.get<uint64_t>();
    if (hi < 0 || u > uint64_t(hi) || (lo > 0 && u < uint64_t(lo)))
      throw InputError(where + ": " + quoteJson(value) + range);
    return int64_t(u);
  }
  if (value.is_number_integer()) {
    const int64_t i = value.get<int64_t>();
    if (i < lo || i > hi) throw InputError(where + ": " + quoteJson(value) + range);
    return i;
  }
  throw InputError(where + ": expected an integer, got " + quoteJson(value));
}

}  // namespace relief

namespace relief {

namespace {

// Digits only, at most 18 of them (fits int64 without overflow).
bool parseDecimal(const std::string& s, int64_t* value) {
  if (s.empty() || s.size() > 18) return false;
  int64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  *value = v;
  return true;
}

}  // namespace

bool parseIntegerPair(const std::string& text, const char* separators, int64_t* first,
                      int64_t* second) {
  const size_t at = text.find_first_of(separators);
  if (at == std::string::npos) return false;
  return parseDecimal(text.substr(0, at), first) && parseDecimal(text.substr(at + 1), second);
}

}  // namespace relief
