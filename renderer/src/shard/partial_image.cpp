#include "shard/partial_image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <tuple>

#include "core/error.h"
#include "image/image_io.h"

namespace fs = std::filesystem;

namespace relief {

namespace {

std::vector<std::string> withoutPartChannels(std::vector<std::string> channels) {
  channels.erase(std::remove(channels.begin(), channels.end(), kNormalLengthChannel),
                 channels.end());
  return channels;
}

std::string describeFrame(int w, int h, int spp) {
  return std::to_string(w) + "x" + std::to_string(h) + ", " + std::to_string(spp) + " spp";
}

struct MissingPiece {
  PixelRect rect;
  SampleRange samples;
};

// Missing cells into rectangles: runs along each row of cells, then runs that continue the
// one above with the same columns and samples.
std::vector<std::string> coalesce(const std::vector<std::vector<MissingPiece>>& rows) {
  std::vector<MissingPiece> done, open;
  for (const auto& row : rows) {
    std::vector<MissingPiece> runs;
    for (const MissingPiece& m : row) {
      bool joined = false;
      for (auto& r : runs)
        if (r.rect.x1 == m.rect.x0 && r.rect.y0 == m.rect.y0 &&
            r.samples.begin == m.samples.begin && r.samples.end == m.samples.end) {
          r.rect.x1 = m.rect.x1;
          joined = true;
          break;
        }
      if (!joined) runs.push_back(m);
    }
    std::vector<MissingPiece> next;
    for (MissingPiece r : runs) {
      for (auto it = open.begin(); it != open.end(); ++it)
        if (it->rect.x0 == r.rect.x0 && it->rect.x1 == r.rect.x1 && it->rect.y1 == r.rect.y0 &&
            it->samples.begin == r.samples.begin && it->samples.end == r.samples.end) {
          r.rect.y0 = it->rect.y0;
          open.erase(it);
          break;
        }
      next.push_back(r);
    }
    done.insert(done.end(), open.begin(), open.end());  // not continued by this row
    open = std::move(next);
  }
  done.insert(done.end(), open.begin(), open.end());
  std::sort(done.begin(), done.end(), [](const MissingPiece& a, const MissingPiece& b) {
    return std::tie(a.rect.y0, a.rect.x0, a.samples.begin) <
           std::tie(b.rect.y0, b.rect.x0, b.samples.begin);
  });
  std::vector<std::string> out;
  for (const auto& m : done)
    out.push_back("crop " + formatCrop(m.rect) + " samples " + formatSampleRange(m.samples));
  return out;
}

PixelRect intersect(const PixelRect& a, const PixelRect& b) {
  return {std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
}

}  // namespace

SampleStats combine(const SampleStats& a, const SampleStats& b) {
  if (a.n == 0) return b;
  if (b.n == 0) return a;
  SampleStats out;
  out.n = a.n + b.n;
  const double delta = b.mean - a.mean;
  out.mean = a.mean + delta * (b.n / out.n);
  out.m2 = a.m2 + b.m2 + delta * delta * (a.n * b.n / out.n);
  return out;
}

SampleStats statsFromMeanVariance(double n, double mean, double varianceOfMean) {
  return {n, mean, varianceOfMean * n * (n - 1)};
}

double varianceOfMean(const SampleStats& s) {
  return s.n > 1 ? s.m2 / (s.n - 1) * (1.0 / s.n) : 0.0;
}

MergePlan planMerge(const std::vector<PartInfo>& parts) {
  if (parts.empty()) throw InputError("relief merge: no parts given");
  const PartInfo& ref = parts.front();
  MergePlan plan;
  plan.width = ref.fullWidth;
  plan.height = ref.fullHeight;
  plan.spp = ref.spp;
  plan.channels = withoutPartChannels(ref.header.channels);
  for (const auto& [k, v] : ref.header.metadata)
    if (k.rfind("relief:", 0) == 0 && k != kMetaCrop && k != kMetaSamples && k != kMetaPartial &&
        k != kMetaMissing)
      plan.metadata[k] = v;

  for (size_t i = 1; i < parts.size(); ++i) {
    const PartInfo& p = parts[i];
    std::error_code ec;
    for (size_t j = 0; j < i; ++j)
      if (p.file == parts[j].file || fs::equivalent(p.file, parts[j].file, ec))
        throw InputError(p.file + ": given twice");
    if (p.fingerprint != ref.fingerprint) {
      // Name the setting that differs when the metadata shows it.
      std::string why;
      for (const char* key : {kMetaFullWidth, kMetaFullHeight, kMetaSpp, kMetaSeed, kMetaIntegrator,
                              kMetaRelief, kMetaScene}) {
        const std::string* a = findMetadata(p.header, key);
        const std::string* b = findMetadata(ref.header, key);
        if (a && b && *a != *b) {
          why = std::string(key) + " " + *a + " vs " + *b;
          break;
        }
      }
      if (why.empty())
        why = std::string(kMetaFingerprint) + " " + p.fingerprint + " vs " + ref.fingerprint +
              ": another scene file or other render settings";
      throw InputError(p.file + " and " + ref.file + " are parts of different renders (" + why +
                       ")");
    }
    if (withoutPartChannels(p.header.channels) != plan.channels)
      throw InputError(p.file + " and " + ref.file + " have different channels");
  }

  // The crops' edges cut the frame into cells that each part covers wholly or not at all.
  std::vector<int> xs = {0, plan.width}, ys = {0, plan.height};
  for (const auto& p : parts) {
    xs.insert(xs.end(), {p.crop.x0, p.crop.x1});
    ys.insert(ys.end(), {p.crop.y0, p.crop.y1});
  }
  for (auto* v : {&xs, &ys}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  const size_t nx = xs.size() - 1, ny = ys.size() - 1;
  std::vector<std::vector<size_t>> holders(nx * ny);
  auto index = [](const std::vector<int>& v, int x) {
    return size_t(std::lower_bound(v.begin(), v.end(), x) - v.begin());
  };
  for (size_t i = 0; i < parts.size(); ++i) {
    const PixelRect& c = parts[i].crop;
    for (size_t cy = index(ys, c.y0); cy < index(ys, c.y1); ++cy)
      for (size_t cx = index(xs, c.x0); cx < index(xs, c.x1); ++cx)
        holders[cy * nx + cx].push_back(i);
  }
  std::vector<std::vector<MissingPiece>> missingRows(ny);
  for (size_t cy = 0; cy < ny; ++cy)
    for (size_t cx = 0; cx < nx; ++cx) {
      std::vector<size_t>& h = holders[cy * nx + cx];
      std::sort(h.begin(), h.end(), [&](size_t a, size_t b) {
        return parts[a].samples.begin < parts[b].samples.begin;
      });
      const PixelRect cell{xs[cx], ys[cy], xs[cx + 1], ys[cy + 1]};
      int covered = 0;
      size_t last = 0;  // the part that reaches furthest so far
      for (size_t k = 0; k < h.size(); ++k) {
        const PartInfo& p = parts[h[k]];
        if (p.samples.begin < covered) {
          const PartInfo& q = parts[last];
          const SampleRange both{p.samples.begin, std::min(p.samples.end, q.samples.end)};
          throw InputError(q.file + " and " + p.file + " overlap: both hold samples " +
                           formatSampleRange(both) + " of the pixels " +
                           formatCrop(intersect(p.crop, q.crop)));
        }
        if (p.samples.begin > covered)
          missingRows[cy].push_back({cell, {covered, p.samples.begin}});
        covered = p.samples.end;
        last = h[k];
      }
      if (covered < plan.spp) missingRows[cy].push_back({cell, {covered, plan.spp}});
    }
  plan.missing = coalesce(missingRows);
  return plan;
}

namespace {

// Without allowIncomplete, missing pieces are an error that names the first eight of them.
void requireComplete(const MergePlan& plan, size_t partCount) {
  if (plan.missing.empty()) return;
  std::string list;
  for (size_t i = 0; i < plan.missing.size() && i < 8; ++i)
    list += (i ? "; " : "") + plan.missing[i];
  if (plan.missing.size() > 8) list += "; and " + std::to_string(plan.missing.size() - 8) + " more";
  throw InputError("the " + std::to_string(partCount) + " parts do not make the whole render (" +
                   describeFrame(plan.width, plan.height, plan.spp) + "): missing: " + list +
                   " (--allow-incomplete writes what there is)");
}

// The merged frame, all zeros, marked relief:partial and relief:missing when pieces are missing.
Image emptyMergedImage(const MergePlan& plan) {
  Image out;
  out.width = plan.width;
  out.height = plan.height;
  out.channels = plan.channels;
  out.metadata = plan.metadata;
  out.pixels.assign(size_t(plan.width) * plan.height * plan.channels.size(), 0.0f);
  if (!plan.missing.empty()) {
    out.metadata[kMetaPartial] = "1";
    std::string list;
    for (const auto& m : plan.missing) list += (list.empty() ? "" : "; ") + m;
    out.metadata[kMetaMissing] = list;
  }
  return out;
}

// How many parts hold each pixel: one = copy its values, more = combine their samples.
std::vector<uint16_t> countHolders(const std::vector<PartInfo>& parts, int w, int h) {
  std::vector<uint16_t> holders(size_t(w) * h, 0);
  for (const auto& p : parts)
    for (int y = p.crop.y0; y < p.crop.y1; ++y)
      for (int x = p.crop.x0; x < p.crop.x1; ++x) {
        uint16_t& n = holders[size_t(y) * w + x];
        if (n < 0xffff) ++n;
      }
  return holders;
}

// How each channel combines (see the header).
enum ChannelKind { kColour, kVariance, kAlpha, kDepth, kNormal, kWeighted, kSame };

struct ChannelRoles {
  std::vector<ChannelKind> kind;
  std::vector<int> partner;  // colour ↔ its variance channel
  int alpha = -1;
  bool normals = false;  // N.X, N.Y and N.Z are all there
};

ChannelRoles classifyChannels(const std::vector<std::string>& channels) {
  const size_t nc = channels.size();
  auto find = [&](const std::string& name) {
    const auto it = std::find(channels.begin(), channels.end(), name);
    return it == channels.end() ? -1 : int(it - channels.begin());
  };
  ChannelRoles roles;
  roles.alpha = find("A");
  roles.normals = find("N.X") >= 0 && find("N.Y") >= 0 && find("N.Z") >= 0;
  std::vector<ChannelKind>& kind = roles.kind;
  std::vector<int>& partner = roles.partner;
  kind.assign(nc, kWeighted);
  partner.assign(nc, -1);
  for (size_t c = 0; c < nc; ++c) {
    const std::string& name = channels[c];
    if (name.rfind("variance.", 0) == 0 && find(name.substr(9)) >= 0) {
      kind[c] = kVariance;
      partner[c] = find(name.substr(9));
      kind[partner[c]] = kColour;
      partner[partner[c]] = int(c);
    }
  }
  for (size_t c = 0; c < nc; ++c) {
    const std::string& name = channels[c];
    if (kind[c] != kWeighted) continue;
    if (name == "A") kind[c] = kAlpha;
    if (name == "Z" && roles.alpha >= 0) kind[c] = kDepth;
    if (roles.normals && (name == "N.X" || name == "N.Y" || name == "N.Z")) kind[c] = kNormal;
    if (isSurfaceChannel(name)) kind[c] = kSame;  // one centre ray, the same in every part
  }
  return roles;
}

// Sample order, so the result does not depend on the order the parts are given in.
std::vector<size_t> sampleOrder(const std::vector<PartInfo>& parts) {
  std::vector<size_t> order(parts.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const PartInfo &p = parts[a], &q = parts[b];
    return std::tie(p.samples.begin, p.crop.y0, p.crop.x0, p.file) <
           std::tie(q.samples.begin, q.crop.y0, q.crop.x0, q.file);
  });
  return order;
}

// The pixels loaded must match the header planMerge read.
void requireUnchanged(const PartInfo& part, const Image& img) {
  if (img.width != part.crop.width() || img.height != part.crop.height() ||
      img.channels != part.header.channels ||
      img.pixels.size() != size_t(img.width) * img.height * img.channels.size())
    throw InputError(part.file + ": changed while merging");
}

// One part's samples of one combined pixel into its slots `a` (count first, then a slot per
// channel): `in` is the part's pixel, src[c] the part's index of merged channel c.
void accumulateSamples(const ChannelRoles& roles, const float* in, const std::vector<int>& src,
                       int lengthChannel, double nb, double* a) {
  const double na = a[0];
  const double coverage = roles.alpha >= 0 ? in[src[roles.alpha]] : 1.0;
  for (size_t c = 0; c < src.size(); ++c) {
    const double v = in[src[c]];
    switch (roles.kind[c]) {
      case kColour: {
        const int var = roles.partner[c];
        const SampleStats s =
            combine({na, a[1 + c], a[1 + var]}, statsFromMeanVariance(nb, v, in[src[var]]));
        a[1 + c] = s.mean;
        a[1 + var] = s.m2;
        break;
      }
      case kVariance:
        break;  // with its colour
      case kDepth:
        a[1 + c] += nb * coverage * v;
        break;
      case kNormal:
        a[1 + c] += nb * in[lengthChannel] * v;
        break;
      case kAlpha:
      case kWeighted:
        a[1 + c] += nb * v;
        break;
      case kSame:
        if (na == 0) a[1 + c] = v;
        break;
    }
  }
  a[0] = na + nb;
}

// One part into the merged image: pixels only it holds are copied, the others accumulated in
// `acc` (stride slots a pixel).
void addPart(const PartInfo& part, const Image& img, const ChannelRoles& roles,
             const std::vector<uint16_t>& holders, size_t stride, std::vector<double>* acc,
             Image* out) {
  const size_t nc = out->channels.size();
  const int w = out->width;
  std::vector<int> src(nc);
  for (size_t c = 0; c < nc; ++c) src[c] = img.channelIndex(out->channels[c]);
  const int lengthChannel = img.channelIndex(kNormalLengthChannel);
  const double nb = part.samples.count();
  const size_t pnc = img.channels.size();
  for (int y = part.crop.y0; y < part.crop.y1; ++y)
    for (int x = part.crop.x0; x < part.crop.x1; ++x) {
      const size_t o = size_t(y) * w + x;
      const float* in =
          &img.pixels[(size_t(y - part.crop.y0) * img.width + (x - part.crop.x0)) * pnc];
      if (holders[o] == 1) {
        for (size_t c = 0; c < nc; ++c) out->pixels[o * nc + c] = in[src[c]];
        continue;
      }
      if (roles.normals && lengthChannel < 0)
        throw InputError(part.file + ": no " + std::string(kNormalLengthChannel) +
                         " channel, which combining its normals with other sample ranges "
                         "needs (render the part with relief render --samples)");
      accumulateSamples(roles, in, src, lengthChannel, nb, &(*acc)[o * stride]);
    }
}

// A combined pixel's final values from its accumulated slots `a`.
void resolveCombinedPixel(const ChannelRoles& roles, const double* a, size_t nc, float* px) {
  const double n = a[0], inv = 1.0 / n;
  double nl = 0;
  for (size_t c = 0; c < nc; ++c)
    if (roles.kind[c] == kNormal) nl += a[1 + c] * a[1 + c];
  nl = nl > 0 ? 1.0 / std::sqrt(nl) : 0.0;
  for (size_t c = 0; c < nc; ++c) {
    switch (roles.kind[c]) {
      case kColour:
        px[c] = float(a[1 + c]);
        break;
      case kVariance:
        px[c] = float(varianceOfMean({n, 0, a[1 + c]}));
        break;
      case kDepth:
        px[c] = a[1 + roles.alpha] > 0 ? float(a[1 + c] / a[1 + roles.alpha]) : 0.0f;
        break;
      case kNormal:
        px[c] = float(a[1 + c] * nl);
        break;
      case kAlpha:
      case kWeighted:
        px[c] = float(a[1 + c] * inv);
        break;
      case kSame:
        px[c] = float(a[1 + c]);
        break;
    }
  }
}

}  // namespace

Image mergeParts(const std::vector<PartInfo>& parts, const std::function<Image(size_t)>& load,
                 bool allowIncomplete) {
  const MergePlan plan = planMerge(parts);
  if (!allowIncomplete) requireComplete(plan, parts.size());
  Image out = emptyMergedImage(plan);
  const size_t nc = plan.channels.size(), npix = size_t(plan.width) * plan.height;
  const std::vector<uint16_t> holders = countHolders(parts, plan.width, plan.height);
  const bool anyCombined =
      std::any_of(holders.begin(), holders.end(), [](uint16_t n) { return n > 1; });
  const ChannelRoles roles = classifyChannels(plan.channels);

  // In double, per combined pixel: the sample count, then one slot per channel (a colour's
  // mean and, in its variance's slot, M2; sums for the rest). As much memory as the film.
  const size_t stride = nc + 1;
  std::vector<double> acc(anyCombined ? npix * stride : 0, 0.0);
  for (size_t i : sampleOrder(parts)) {
    const Image img = load(i);
    requireUnchanged(parts[i], img);
    addPart(parts[i], img, roles, holders, stride, &acc, &out);
  }

  if (anyCombined)
    for (size_t o = 0; o < npix; ++o)
      if (holders[o] >= 2) resolveCombinedPixel(roles, &acc[o * stride], nc, &out.pixels[o * nc]);
  return out;
}

}  // namespace relief
