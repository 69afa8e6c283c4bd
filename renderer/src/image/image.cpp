#include "image/image.h"

namespace relief {

int Image::channelIndex(const std::string& name) const {
  for (size_t i = 0; i < channels.size(); ++i)
    if (channels[i] == name) return int(i);
  return -1;
}

}  // namespace relief
