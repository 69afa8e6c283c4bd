// Guards for JSON read from files: a nesting limit checked on the text before anything
// recurses into the value (nlohmann's copy, dump and our readers all recurse), a cutter for
// values quoted in error messages, and the nearest-key suggestion for unknown keys.
#pragma once
#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace relief {

// Deeper arrays/objects than this are refused: real scenes, studies, suites and glTF files
// stay far below it, and every recursive walk over 256 levels is safe on any stack.
constexpr int kMaxJsonDepth = 256;

// Throws InputError "<file>:<line>: JSON nested deeper than 256 levels ..." when `text`
// nests arrays/objects deeper than kMaxJsonDepth. Iterative; strings are skipped.
void checkJsonDepth(const std::string& text, const std::string& file);

// Parses `text` (already read from `file`) after checkJsonDepth; syntax errors become
// InputError naming the file and the line:column.
nlohmann::json parseJsonText(const std::string& text, const std::string& file);
// Reads and parses a JSON file the same way; "cannot open" is an InputError too.
nlohmann::json parseJsonFileChecked(const std::string& file);

// The value as JSON text for an error message, cut to about `maxChars` characters with "…"
// when longer, so a huge value never floods the terminal.
std::string quoteJson(const nlohmann::json& value, size_t maxChars = 80);

// The known key nearest to `key` by edit distance (empty when `known` is empty).
std::string nearestKey(const std::string& key, const std::vector<std::string>& known);

// Warns once (stderr) for each key of `object` not in `known`, naming `where` (file and the
// JSON path of the object) and the nearest known key. "comment" is always allowed.
void warnUnknownKeys(const nlohmann::json& object, const std::vector<std::string>& known,
                     const std::string& where);

// An integer in [lo, hi] (64-bit, so 4294967298 is not 2): throws InputError
// "<where>: <value as given> is out of range (lo..hi)" or "expected an integer, got ...".
int64_t checkedInteger(const nlohmann::json& value, int64_t lo, int64_t hi,
                       const std::string& where);

}  // namespace relief

namespace relief {

// Two decimal integers separated by one of `separators` ("xX" for WxH, "/" for I/N), each
// parsed whole into 64 bits (so 4294967328x24 is not 32x24); false for any other form (signs,
// spaces, trailing text, more than 18 digits). Range checks are the caller's.
bool parseIntegerPair(const std::string& text, const char* separators, int64_t* first,
                      int64_t* second);

}  // namespace relief
