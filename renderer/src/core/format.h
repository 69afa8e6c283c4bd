// Text from numbers: the one printf-into-a-string helper, and the number formats relief's
// files share.
#pragma once
#include <cstdint>
#include <string>

namespace relief {

// printf into a std::string, of any length.
std::string formatString(const char* format, ...) __attribute__((format(printf, 1, 2)));

// "%.9g": enough digits that a float reads back exactly (cache keys, CSV cells, metadata).
std::string exactNumber(double v);

}  // namespace relief
