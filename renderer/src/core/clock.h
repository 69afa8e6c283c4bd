// Wall-clock time as people read it in files relief writes (lock files, reference metadata).
#pragma once
#include <string>

namespace relief {

// Now, in UTC, as ISO 8601: "2026-12-22T04:35:53Z".
std::string utcNow();

}  // namespace relief
