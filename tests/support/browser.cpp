#include "support/browser.h"

#include <set>

#include "regress/regress_helpers.h"

namespace relief::test {

std::string findChromium() {
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    const std::string path = findOnPath(name);
    if (!path.empty()) return path;
  }
  return "";
}

std::string noChromiumMessage(const std::string& page) {
  return "headless Chromium is needed to test " + page +
         " and was not found on PATH (chromium, chromium-browser or google-chrome): install it "
         "with `apt-get install -y chromium` (scripts/install-deps.sh lists it)";
}

ProcessResult runHeadlessChromium(const std::string& binary, const TempDir& profile,
                                  const std::vector<std::string>& extra, const std::string& url) {
  std::vector<std::string> args = {"--headless",
                                   "--no-sandbox",
                                   "--disable-gpu",
                                   "--no-first-run",
                                   "--user-data-dir=" + profile.path().string(),
                                   "--enable-logging=stderr",
                                   "--v=0",
                                   "--virtual-time-budget=10000"};
  args.insert(args.end(), extra.begin(), extra.end());
  args.push_back(url);
  return runProgram(binary, args, 180);
}

std::string fileUrl(const std::filesystem::path& page, const std::string& hash) {
  return "file://" + std::filesystem::absolute(page).string() + hash;
}

std::vector<std::string> consoleLines(const std::string& log) {
  std::vector<std::string> lines;
  size_t start = 0;
  while (start < log.size()) {
    size_t end = log.find('\n', start);
    if (end == std::string::npos) end = log.size();
    const std::string line = log.substr(start, end - start);
    if (line.find(":CONSOLE") != std::string::npos) lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

std::string attribute(const std::string& dom, const std::string& name) {
  const std::string key = name + "=\"";
  const size_t pos = dom.find(key);
  if (pos == std::string::npos) return "";
  const size_t end = dom.find('"', pos + key.size());
  return dom.substr(pos + key.size(), end - pos - key.size());
}

size_t distinctColours(const Image& screenshot) {
  std::set<uint32_t> colours;
  const size_t nc = screenshot.channels.size();
  const std::vector<float>& p = screenshot.pixels;
  for (size_t i = 0; i + 2 < p.size(); i += nc)
    colours.insert(uint32_t(p[i] * 255) << 16 | uint32_t(p[i + 1] * 255) << 8 |
                   uint32_t(p[i + 2] * 255));
  return colours.size();
}

}  // namespace relief::test
