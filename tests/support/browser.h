// Headless Chromium for the tests that open relief's HTML pages (report.html, compare.html)
// from file://: finding the browser, running it, and reading back what the page did.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "image/image.h"
#include "support/cli_helpers.h"

namespace relief::test {

// Chromium on PATH (chromium, chromium-browser or google-chrome), or "".
std::string findChromium();

// Why a browser test fails without Chromium: a skipped browser test would pass CI with the
// page never looked at. `page` names what the test looks at ("report.html").
std::string noChromiumMessage(const std::string& page);

// Chromium headless with a private profile in `profile`, console messages on stderr as
// "CONSOLE" lines, 10 s of virtual time, opening `url` after the `extra` arguments.
ProcessResult runHeadlessChromium(const std::string& binary, const TempDir& profile,
                                  const std::vector<std::string>& extra, const std::string& url);
// file:// of `page` (made absolute), with `hash` appended.
std::string fileUrl(const std::filesystem::path& page, const std::string& hash = "");

// The console messages in Chromium's stderr log.
std::vector<std::string> consoleLines(const std::string& log);
// The value of the first `name="..."` attribute in `dom`, or "".
std::string attribute(const std::string& dom, const std::string& name);
// How many 8-bit RGB colours a screenshot holds: a blank or broken page has few.
size_t distinctColours(const Image& screenshot);

}  // namespace relief::test
