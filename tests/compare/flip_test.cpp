// ꟻLIP: exact zeros for identical images, closed forms on uniform images (where the spatial
// filters and feature detectors must do nothing), orderings the paper's model predicts (blur,
// brightness steps, the Hunt effect, viewing distance), and the HDR extension's exposure range.
#include "compare/flip.h"

#include <gtest/gtest.h>
#include <relief/plugin.h>

#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>

#include "support/rgba_image.h"

namespace relief {
namespace {

using test::makeImage;

Image uniform(int w, int h, Color c) {
  return makeImage(w, h, [c](int, int) { return c; });
}

Image noise(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Image img = makeImage(w, h, [](int, int) { return Color(0); });
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = u(rng);
  return img;
}

Image checkerboard(int w, int h, int square) {
  return makeImage(w, h, [square](int x, int y) {
    return Color(((x / square + y / square) % 2) ? 0.9f : 0.02f);
  });
}

// Gaussian blur (clamp-to-edge), independent of the implementation under test.
Image blurred(const Image& src, double sigma) {
  const int r = int(std::ceil(3 * sigma));
  std::vector<double> k(2 * r + 1);
  double sum = 0;
  for (int i = -r; i <= r; ++i) sum += k[i + r] = std::exp(-i * i / (2 * sigma * sigma));
  for (double& v : k) v /= sum;
  Image tmp = src, out = src;
  for (int pass = 0; pass < 2; ++pass) {
    const Image& in = pass == 0 ? src : tmp;
    Image& dst = pass == 0 ? tmp : out;
    for (int y = 0; y < src.height; ++y)
      for (int x = 0; x < src.width; ++x)
        for (int c = 0; c < 3; ++c) {
          double acc = 0;
          for (int i = -r; i <= r; ++i) {
            const int xx = pass == 0 ? std::clamp(x + i, 0, src.width - 1) : x;
            const int yy = pass == 1 ? std::clamp(y + i, 0, src.height - 1) : y;
            acc += k[i + r] * in.at(xx, yy, c);
          }
          dst.at(x, y, c) = float(acc);
        }
  }
  return out;
}

// The paper's colour error for two uniform colours given their Hunt-adjusted CIELab values,
// from textbook CIELab numbers for green and blue (sRGB primaries, D65): on uniform images the
// CSF filters and feature detectors change nothing, so this is the whole of FLIP.
double uniformFlip(double L1, double a1, double b1, double L2, double a2, double b2) {
  auto hunt = [](double L, double& a, double& b) {
    a *= 0.01 * L;
    b *= 0.01 * L;
  };
  hunt(L1, a1, b1);
  hunt(L2, a2, b2);
  double gL = 87.7347, ga = -86.1827, gb = 83.1793;
  double bL = 32.3026, ba = 79.1967, bb = -107.8637;
  hunt(gL, ga, gb);
  hunt(bL, ba, bb);
  const double cmax = std::pow(std::abs(gL - bL) + std::hypot(ga - ba, gb - bb), 0.7);
  const double d = std::pow(std::abs(L1 - L2) + std::hypot(a1 - a2, b1 - b2), 0.7);
  const double pc = 0.4 * cmax;
  return d < pc ? 0.95 * d / pc : 0.95 + (d - pc) / (cmax - pc) * 0.05;
}

// CIE L* of a neutral grey with linear value y (a* = b* = 0 for greys under D65).
double greyLightness(double y) {
  const double delta = 6.0 / 29.0;
  const double f = y > delta * delta * delta ? std::cbrt(y) : y / (3 * delta * delta) + 4.0 / 29.0;
  return 116 * f - 16;
}

// A direct transcription of the paper for checking the separable implementation: full 2D
// kernels, plain clamp-to-edge correlation, double precision. Slow, so only for small images.
namespace direct {

const double kPi = 3.14159265358979323846;
// Linear sRGB to XYZ (D65), and XYZ of white, by which XYZ is normalised.
const double kM[3][3] = {{10135552.0 / 24577794, 8788810.0 / 24577794, 4435075.0 / 24577794},
                         {2613072.0 / 12288897, 8788810.0 / 12288897, 887015.0 / 12288897},
                         {1425312.0 / 73733382, 8788810.0 / 73733382, 70074185.0 / 73733382}};
const double kWhite[3] = {kM[0][0] + kM[0][1] + kM[0][2], kM[1][0] + kM[1][1] + kM[1][2],
                          kM[2][0] + kM[2][1] + kM[2][2]};

void xyz(const double rgb[3], double out[3]) {
  for (int i = 0; i < 3; ++i)
    out[i] = (kM[i][0] * rgb[0] + kM[i][1] * rgb[1] + kM[i][2] * rgb[2]) / kWhite[i];
}

double det(const double m[3][3]) {
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

// The inverse of xyz(): M·rgb = target·white, by Cramer's rule.
void solve(const double target[3], double rgb[3]) {
  double b[3], A[3][3];
  for (int i = 0; i < 3; ++i) b[i] = target[i] * kWhite[i];
  const double d = det(kM);
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) A[i][j] = j == c ? b[i] : kM[i][j];
    rgb[c] = det(A) / d;
  }
}

// CIELab with the Hunt adjustment (a*, b* scaled by L*/100).
void huntLab(const double rgb[3], double out[3]) {
  double t[3];
  xyz(rgb, t);
  const double delta = 6.0 / 29.0;
  for (double& v : t)
    v = v > delta * delta * delta ? std::cbrt(v) : v / (3 * delta * delta) + 4.0 / 29.0;
  out[0] = 116 * t[1] - 16;
  out[1] = 0.01 * out[0] * 500 * (t[0] - t[1]);
  out[2] = 0.01 * out[0] * 200 * (t[1] - t[2]);
}

double hyab(const double a[3], const double b[3]) {
  return std::abs(a[0] - b[0]) + std::hypot(a[1] - b[1], a[2] - b[2]);
}

// A square kernel of (2·radius + 1)² weights, row-major.
struct Kernel {
  int radius = 0;
  std::vector<double> weights;
};

// The contrast sensitivity functions of the three opponent channels, each normalised to sum 1.
std::vector<Kernel> csfKernels(double ppd) {
  const double pi = kPi;
  const double terms[3][4] = {
      {1, 0.0047, 0, 1e-5}, {1, 0.0053, 0, 1e-5}, {34.1, 0.04, 13.5, 0.025}};
  const int rc = int(std::ceil(3 * std::sqrt(0.04 / (2 * pi * pi)) * ppd)), nc = 2 * rc + 1;
  std::vector<Kernel> csf(3);
  for (int k = 0; k < 3; ++k) {
    csf[k].radius = rc;
    csf[k].weights.resize(nc * nc);
    double sum = 0;
    for (int y = -rc; y <= rc; ++y)
      for (int x = -rc; x <= rc; ++x) {
        const double z = (x * x + y * y) / (ppd * ppd);
        const double v =
            terms[k][0] * std::sqrt(pi / terms[k][1]) * std::exp(-pi * pi * z / terms[k][1]) +
            terms[k][2] * std::sqrt(pi / terms[k][3]) * std::exp(-pi * pi * z / terms[k][3]);
        sum += csf[k].weights[(y + rc) * nc + x + rc] = v;
      }
    for (double& v : csf[k].weights) v /= sum;
  }
  return csf;
}

// The edge (first derivative of a Gaussian in x) or point (second derivative) detector, its
// positive and its negative weights each normalised to sum ±1.
Kernel featureKernel(double ppd, bool edge) {
  const double sd = 0.5 * 0.082 * ppd;
  const int rf = int(std::ceil(3 * sd)), nf = 2 * rf + 1;
  Kernel kernel{rf, std::vector<double>(nf * nf)};
  double pos = 0, neg = 0;
  for (int y = -rf; y <= rf; ++y)
    for (int x = -rf; x <= rf; ++x) {
      const double g = std::exp(-(x * x + y * y) / (2 * sd * sd));
      const double v = edge ? -x * g : (x * x / (sd * sd) - 1) * g;
      kernel.weights[(y + rf) * nf + x + rf] = v;
      (v > 0 ? pos : neg) += v;
    }
  for (double& v : kernel.weights) v = v > 0 ? v / pos : v / -neg;
  return kernel;
}

// The w×h plane correlated with k (or its transpose) at (x, y), clamping at the edges.
double correlate(const std::vector<double>& plane, int w, int h, const Kernel& k, int x, int y,
                 bool transpose) {
  double acc = 0;
  const int r = k.radius, n = 2 * r + 1;
  for (int j = -r; j <= r; ++j)
    for (int i = -r; i <= r; ++i) {
      const double weight =
          transpose ? k.weights[(i + r) * n + j + r] : k.weights[(j + r) * n + i + r];
      acc += weight * plane[std::clamp(y + j, 0, h - 1) * w + std::clamp(x + i, 0, w - 1)];
    }
  return acc;
}

// The image in the opponent space the CSFs filter: L*, 500·(X − Y), 200·(Y − Z) of the cube roots.
std::vector<std::vector<double>> opponentPlanes(const Image& img) {
  const int w = img.width, h = img.height;
  std::vector<std::vector<double>> opp(3, std::vector<double>(w * h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double rgb[3], t[3];
      for (int c = 0; c < 3; ++c) rgb[c] = std::clamp(double(img.at(x, y, c)), 0.0, 1.0);
      xyz(rgb, t);
      opp[0][y * w + x] = 116 * t[1] - 16;
      opp[1][y * w + x] = 500 * (t[0] - t[1]);
      opp[2][y * w + x] = 200 * (t[1] - t[2]);
    }
  return opp;
}

struct Kernels {
  std::vector<Kernel> csf;
  Kernel edge, point;
};

// Per pixel: the CSF-filtered colour in Hunt-adjusted Lab, and the edge and point strengths.
struct Planes {
  std::vector<double> lab, edges, points;
};

Planes filteredPlanes(const Image& img, const Kernels& k) {
  const int w = img.width, h = img.height;
  const std::vector<std::vector<double>> opp = opponentPlanes(img);
  Planes o;
  o.lab.resize(3 * w * h);
  o.edges.resize(w * h);
  o.points.resize(w * h);
  std::vector<double> yn(w * h);
  for (int i = 0; i < w * h; ++i) yn[i] = (opp[0][i] + 16) / 116;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double f[3], rgb[3];
      for (int c = 0; c < 3; ++c) f[c] = correlate(opp[c], w, h, k.csf[c], x, y, false);
      const double fy = (f[0] + 16) / 116, t[3] = {fy + f[1] / 500, fy, fy - f[2] / 200};
      solve(t, rgb);
      for (double& v : rgb) v = std::clamp(v, 0.0, 1.0);
      huntLab(rgb, &o.lab[3 * (y * w + x)]);
      o.edges[y * w + x] = std::hypot(correlate(yn, w, h, k.edge, x, y, false),
                                      correlate(yn, w, h, k.edge, x, y, true));
      o.points[y * w + x] = std::hypot(correlate(yn, w, h, k.point, x, y, false),
                                       correlate(yn, w, h, k.point, x, y, true));
    }
  return o;
}

}  // namespace direct

std::vector<double> directFlip(const Image& refImage, const Image& testImage, double ppd) {
  using namespace direct;
  const int w = refImage.width, h = refImage.height;
  const Kernels kernels{csfKernels(ppd), featureKernel(ppd, true), featureKernel(ppd, false)};
  const Planes r = filteredPlanes(refImage, kernels), t = filteredPlanes(testImage, kernels);
  double green[3] = {0, 1, 0}, blue[3] = {0, 0, 1}, g[3], b[3];
  huntLab(green, g);
  huntLab(blue, b);
  const double cmax = std::pow(hyab(g, b), 0.7), pc = 0.4 * cmax;
  std::vector<double> map(w * h);
  for (int i = 0; i < w * h; ++i) {
    const double d = std::pow(hyab(&r.lab[3 * i], &t.lab[3 * i]), 0.7);
    const double colour = d < pc ? 0.95 * d / pc : 0.95 + (d - pc) / (cmax - pc) * 0.05;
    const double feature =
        std::sqrt(std::max(std::abs(r.edges[i] - t.edges[i]), std::abs(r.points[i] - t.points[i])) /
                  std::sqrt(2.0));
    map[i] = std::pow(colour, 1 - feature);
  }
  return map;
}

TEST(Flip, SeparableFiltersMatchTheDirect2DFormulation) {
  // Colourful noise, blurred a little so the features are not all at the pixel scale, against
  // a shifted and differently blurred copy: exercises every channel's filter and both detectors.
  const Image a = blurred(noise(36, 28, 21), 0.8);
  Image b = blurred(noise(36, 28, 21), 1.6);
  for (float& v : b.pixels) v = 0.9f * v + 0.05f;
  for (float ppd : {20.0f, 67.0f}) {
    const FlipResult fast = flip(a, b, ppd);
    const std::vector<double> direct = directFlip(a, b, ppd);
    double worst = 0;
    for (size_t i = 0; i < direct.size(); ++i)
      worst = std::max(worst, std::abs(fast.map[i] - direct[i]));
    EXPECT_LT(worst, 1e-4) << "ppd " << ppd;
  }
}

TEST(Flip, IdenticalImagesGiveZeroEverywhere) {
  const Image img = noise(64, 48, 1);
  const FlipResult r = flip(img, img);
  ASSERT_EQ(r.width, 64);
  ASSERT_EQ(r.height, 48);
  ASSERT_EQ(r.map.size(), size_t(64 * 48));
  for (float v : r.map) ASSERT_EQ(v, 0.0f);
  EXPECT_EQ(r.mean, 0.0f);
}

TEST(Flip, MapIsInUnitRangeAndMeanIsItsAverage) {
  const Image a = noise(50, 40, 2), b = noise(50, 40, 3);
  const FlipResult r = flip(a, b);
  double sum = 0;
  for (float v : r.map) {
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(v, 1.0f);
    sum += v;
  }
  EXPECT_NEAR(r.mean, sum / r.map.size(), 1e-6);
  EXPECT_GT(r.mean, 0.3f);  // independent noise is very different
}

TEST(Flip, IsSymmetric) {
  const Image a = noise(40, 30, 4), b = blurred(noise(40, 30, 4), 1.0);
  const FlipResult ab = flip(a, b), ba = flip(b, a);
  ASSERT_EQ(ab.map.size(), ba.map.size());
  for (size_t i = 0; i < ab.map.size(); ++i) ASSERT_NEAR(ab.map[i], ba.map[i], 1e-6f) << i;
}

TEST(Flip, BlackVersusWhiteMatchesClosedForm) {
  const FlipResult r = flip(uniform(32, 32, Color(0)), uniform(32, 32, Color(1)));
  const double expected = uniformFlip(0, 0, 0, 100, 0, 0);  // ≈ 0.967
  EXPECT_GT(expected, 0.95);
  for (float v : r.map) ASSERT_NEAR(v, expected, 2e-3);
  EXPECT_NEAR(r.mean, expected, 2e-3);
}

TEST(Flip, UniformGreyStepsMatchClosedFormAndIncrease) {
  const float base = 0.214f;  // sRGB 0.5
  float previous = 0;
  for (float step : {0.01f, 0.1f, 0.5f}) {
    const FlipResult r = flip(uniform(24, 24, Color(base)), uniform(24, 24, Color(base + step)));
    const double expected =
        uniformFlip(greyLightness(base), 0, 0, greyLightness(base + step), 0, 0);
    EXPECT_NEAR(r.mean, expected, 2e-3) << "step " << step;
    EXPECT_GT(r.mean, previous) << "step " << step;
    previous = r.mean;
  }
}

TEST(Flip, OutOfRangeValuesAreClampedLikeADisplay) {
  // 1.5 and 3 both show as white; -1 shows as black.
  EXPECT_EQ(flip(uniform(16, 16, Color(1.5f)), uniform(16, 16, Color(3.0f))).mean, 0.0f);
  const FlipResult r = flip(uniform(16, 16, Color(-1.0f)), uniform(16, 16, Color(0.0f)));
  EXPECT_EQ(r.mean, 0.0f);
}

TEST(Flip, HeavierBlurOfACheckerboardIsWorse) {
  const Image checker = checkerboard(96, 96, 8);
  const float slight = flip(checker, blurred(checker, 0.6)).mean;
  const float heavy = flip(checker, blurred(checker, 3.0)).mean;
  EXPECT_GT(slight, 0.0f);
  EXPECT_LT(slight, heavy);
}

// CIELab (D65) → linear sRGB, with textbook constants, for building test colours.
Color labToLinearRgb(double L, double a, double b) {
  const double delta = 6.0 / 29.0;
  auto finv = [delta](double f) {
    return f > delta ? f * f * f : 3 * delta * delta * (f - 4.0 / 29.0);
  };
  const double fy = (L + 16) / 116;
  const double X = 0.95047 * finv(fy + a / 500), Y = finv(fy), Z = 1.08883 * finv(fy - b / 200);
  return Color(float(3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z),
               float(-0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z),
               float(0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z));
}

TEST(Flip, HuntEffectMakesDarkChromaShiftsLessVisible) {
  // The same CIELab shift, a* from −6 to +6 at constant L*, in a light and in a dark region.
  // Plain ΔE would score both 12; the Hunt adjustment scales chroma by L*/100, so FLIP must
  // score the dark pair lower, by the closed form.
  auto pairError = [](double L) {
    const Color from = labToLinearRgb(L, -6, 0), to = labToLinearRgb(L, 6, 0);
    for (int c = 0; c < 3; ++c) {
      EXPECT_GT(from[c], 0.0f);  // in gamut, so nothing is clamped
      EXPECT_GT(to[c], 0.0f);
    }
    const FlipResult r = flip(uniform(24, 24, from), uniform(24, 24, to));
    EXPECT_NEAR(r.mean, uniformFlip(L, -6, 0, L, 6, 0), 3e-3) << "L* " << L;
    return r.mean;
  };
  const float light = pairError(80), dark = pairError(20);
  EXPECT_GT(dark, 0.0f);
  EXPECT_GT(light, 1.5f * dark);
}

TEST(Flip, FineDetailMattersLessFromFarther) {
  // A one-pixel checkerboard against its mean grey, scored away from the image borders: the
  // more pixels per degree (the farther the observer), the more the contrast sensitivity
  // filters average it away.
  const Image fine = checkerboard(64, 64, 1);
  const Image grey = uniform(64, 64, Color(0.5f * (0.9f + 0.02f)));
  auto centralMean = [&](float ppd) {
    const FlipResult r = flip(fine, grey, ppd);
    double sum = 0;
    int n = 0;
    for (int y = 20; y < 44; ++y)
      for (int x = 20; x < 44; ++x, ++n) sum += r.map[y * 64 + x];
    return sum / n;
  };
  const double near = centralMean(5.0f), middle = centralMean(20.0f), far = centralMean(67.0f);
  EXPECT_GT(near, 0.5);
  EXPECT_GT(near, middle);
  EXPECT_GT(middle, far);
}

TEST(Flip, AnEdgeMovedByOnePixelIsLocal) {
  // Moving a black/white edge by one pixel is visible next to the edge and, beyond the filter
  // radii (10 and 9 pixels at 67 PPD), changes nothing at all.
  const Image a = makeImage(64, 32, [](int x, int) { return Color(x < 32 ? 0.0f : 1.0f); });
  const Image b = makeImage(64, 32, [](int x, int) { return Color(x < 33 ? 0.0f : 1.0f); });
  const FlipResult r = flip(a, b);
  EXPECT_GT(r.map[16 * 64 + 32], 0.4f);
  EXPECT_EQ(r.map[16 * 64 + 2], 0.0f);
  EXPECT_EQ(r.map[16 * 64 + 61], 0.0f);
}

TEST(Flip, NaNsCountAsBlack) {
  Image a = uniform(16, 16, Color(0.0f));
  Image b = a;
  b.at(5, 5, 1) = std::nanf("");
  const FlipResult r = flip(a, b);
  for (float v : r.map) ASSERT_EQ(v, 0.0f);
}

TEST(Flip, RejectsMismatchedOrIncompleteImages) {
  EXPECT_THROW(flip(uniform(8, 8, Color(0)), uniform(8, 9, Color(0))), std::invalid_argument);
  Image noBlue = uniform(8, 8, Color(0));
  noBlue.channels[2] = "Z";
  EXPECT_THROW(flip(uniform(8, 8, Color(0)), noBlue), std::invalid_argument);
  EXPECT_THROW(flip(uniform(8, 8, Color(0)), uniform(8, 8, Color(0)), 0.0f), std::invalid_argument);
}

TEST(Flip, ChannelOrderDoesNotMatter) {
  const Image a = noise(20, 20, 7), b = noise(20, 20, 8);
  Image shuffled;
  shuffled.width = b.width;
  shuffled.height = b.height;
  shuffled.channels = {"A", "B", "G", "R"};
  shuffled.pixels.resize(b.pixels.size());
  for (int y = 0; y < b.height; ++y)
    for (int x = 0; x < b.width; ++x)
      for (int c = 0; c < 4; ++c) shuffled.at(x, y, 3 - c) = b.at(x, y, c);
  EXPECT_EQ(flip(a, b).map, flip(a, shuffled).map);
}

// ---------------------------------------------------------------------------------------------
// HDR-FLIP

TEST(HdrFlip, AcesCurveIsMonotoneFromZeroToOne) {
  EXPECT_EQ(acesToneMap(0.0f), 0.0f);
  EXPECT_EQ(acesToneMap(-3.0f), 0.0f);
  EXPECT_NEAR(acesToneMap(1e9f), 1.0f, 1e-6f);
  // Strictly increasing until the fit reaches 1 (its asymptote 2.51/2.43 is above 1).
  float previous = 0;
  for (float x = 0.01f; x < 100.0f; x *= 1.1f) {
    const float y = acesToneMap(x);
    if (previous < 1.0f)
      ASSERT_GT(y, previous) << x;
    else
      ASSERT_EQ(y, 1.0f) << x;
    previous = y;
  }
  EXPECT_EQ(previous, 1.0f);
}

TEST(HdrFlip, ExposureRangeMapsMaxAndMedianTo085) {
  // Luminances 0 (ignored: background), 0.5, 1, 2, 8 (grey pixels, so Y = value).
  const float values[] = {0.0f, 0.5f, 1.0f, 2.0f, 8.0f, 0.0f};
  const Image ref = makeImage(6, 1, [&](int x, int) { return Color(values[x]); });
  const ExposureRange range = hdrFlipExposureRange(ref);
  const double median = 0.5 * (1.0 + 2.0);  // of the non-zero luminances
  EXPECT_NEAR(acesToneMap(std::exp2(range.start) * 8.0f), 0.85f, 1e-4f);
  EXPECT_NEAR(acesToneMap(float(std::exp2(range.stop) * median)), 0.85f, 1e-4f);
  EXPECT_NEAR(range.stop - range.start, std::log2(8.0 / median), 1e-5);
  EXPECT_EQ(range.count, std::max(2, int(std::ceil(range.stop - range.start))));

  const ExposureRange single = hdrFlipExposureRange(uniform(4, 4, Color(3.0f)));
  EXPECT_EQ(single.count, 1);
  EXPECT_EQ(hdrFlipExposureRange(uniform(4, 4, Color(0.0f))).count, 1);
}

TEST(HdrFlip, SeesDifferencesAboveDisplayWhite) {
  // Both images are white on a display, so LDR-FLIP sees nothing; tone mapping at a short
  // exposure separates 2 from 8.
  auto scene = [](float bright) {
    return makeImage(48, 48, [bright](int x, int) { return Color(x < 24 ? 0.05f : bright); });
  };
  const Image ref = scene(8.0f), test = scene(2.0f);
  EXPECT_EQ(flip(ref, test).mean, 0.0f);
  const HdrFlipResult r = hdrFlip(ref, test);
  EXPECT_GE(r.exposures.count, 2);
  EXPECT_GT(r.mean, 0.1f);
  for (float v : r.map) {
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(v, 1.0f);
  }
  for (float v : hdrFlip(ref, ref).map) ASSERT_EQ(v, 0.0f);
}

TEST(HdrFlip, IsTheMaximumOfLdrFlipOverToneMappedExposures) {
  const Image ref = noise(32, 24, 11), test = blurred(noise(32, 24, 11), 1.5);
  auto toneMapped = [](const Image& img, float exposure) {
    Image out = img;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        for (int c = 0; c < 3; ++c)
          out.at(x, y, c) = acesToneMap(std::exp2(exposure) * img.at(x, y, c));
    return out;
  };
  const ExposureRange range{-1.0f, 2.0f, 4};
  const HdrFlipResult hdr = hdrFlip(ref, test, 67.0f, range);
  std::vector<float> expected(hdr.map.size(), 0.0f);
  for (int e = 0; e < 4; ++e) {
    const float exposure = -1.0f + float(e);
    const FlipResult ldr = flip(toneMapped(ref, exposure), toneMapped(test, exposure));
    for (size_t i = 0; i < expected.size(); ++i) expected[i] = std::max(expected[i], ldr.map[i]);
  }
  for (size_t i = 0; i < expected.size(); ++i) ASSERT_NEAR(hdr.map[i], expected[i], 1e-5f) << i;
}

}  // namespace
}  // namespace relief
