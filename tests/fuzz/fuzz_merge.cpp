// libFuzzer target: the part headers `relief merge` trusts (an EXR's size, data window,
// channels and relief:* metadata), checked, planned and merged as the command does.
//
// The input is text, one part after another separated by a line "--"; each line "key=value":
// w, h, x, y, fw, fh (the data window and frame), ch (comma-separated channel names), anything
// else a metadata attribute (relief:spp=16, relief:crop=0,0,8,4, ...). The parts' pixels are 0.
#include <sstream>

#include "fuzz_support.h"
#include "shard/partial_image.h"

namespace {

int toInt(const std::string& s) {
  try {
    return std::stoi(s);
  } catch (...) {
    return 0;
  }
}

std::vector<relief::Image> parseHeaders(const std::string& text) {
  std::vector<relief::Image> headers(1);
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line) && headers.size() <= 8;) {
    if (line == "--") {
      headers.emplace_back();
      continue;
    }
    const size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    relief::Image& h = headers.back();
    if (key == "w")
      h.width = toInt(value);
    else if (key == "h")
      h.height = toInt(value);
    else if (key == "x")
      h.originX = toInt(value);
    else if (key == "y")
      h.originY = toInt(value);
    else if (key == "fw")
      h.fullWidth = toInt(value);
    else if (key == "fh")
      h.fullHeight = toInt(value);
    else if (key == "ch") {
      std::istringstream names(value);
      for (std::string c; std::getline(names, c, ',');) h.channels.push_back(c);
    } else
      h.metadata[key] = value;
  }
  return headers;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<relief::Image> headers =
      parseHeaders(std::string(reinterpret_cast<const char*>(data), size));
  relief::fuzz::expectSuccessOrInputError([&] {
    std::vector<relief::PartInfo> parts;
    for (size_t i = 0; i < headers.size(); ++i)
      parts.push_back(relief::describePart("part" + std::to_string(i) + ".exr", headers[i]));
    // An EXR's pixels are as many as its header says; headers beyond what a test may allocate
    // stop here (the real command would read them from a file that size).
    size_t pixels = 0;
    for (const relief::PartInfo& p : parts)
      pixels += size_t(p.header.width) * size_t(p.header.height) * p.header.channels.size();
    if (pixels > (size_t(1) << 22)) return;
    (void)relief::mergeParts(
        parts,
        [&](size_t i) {
          relief::Image image = parts[i].header;
          image.pixels.assign(size_t(image.width) * image.height * image.channels.size(), 0.0f);
          return image;
        },
        true);
  });
  return 0;
}
