// Normal and Student-t tails and quantiles for the regression statistics; see distributions.h.
// The incomplete beta function is the continued fraction of Numerical Recipes (modified Lentz),
// which converges quickly for x < (a + 1) / (a + b + 2) and is used through the symmetry
// I_x(a, b) = 1 − I_{1−x}(b, a) otherwise.
#include "regress/distributions.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace relief::regress {

namespace {

double betaContinuedFraction(double a, double b, double x) {
  constexpr double tiny = 1e-300, eps = 1e-16;
  const double qab = a + b, qap = a + 1, qam = a - 1;
  double c = 1, d = 1 - qab * x / qap;
  if (std::fabs(d) < tiny) d = tiny;
  d = 1 / d;
  double h = d;
  for (int m = 1; m <= 10000; ++m) {
    const int m2 = 2 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1 + aa * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1 + aa / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1 + aa * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1 + aa / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1) < eps) break;
  }
  return h;
}

// Regularised incomplete beta I_x(a, b).
double incompleteBeta(double a, double b, double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  const double logFront =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  const double front = std::exp(logFront);
  if (x < (a + 1) / (a + b + 2)) return front * betaContinuedFraction(a, b, x) / a;
  return 1 - front * betaContinuedFraction(b, a, 1 - x) / b;
}

}  // namespace

double normalQuantile(double p) {
  if (!(p > 0)) return -std::numeric_limits<double>::infinity();
  if (!(p < 1)) return std::numeric_limits<double>::infinity();
  // Acklam's coefficients.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  constexpr double low = 0.02425, high = 1 - low;
  double x;
  if (p < low) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= high) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  // One Halley step on Φ(x) − p, with Φ from erfc (accurate in the lower tail). For the upper
  // tail refine on the complement so the step does not lose digits to 1 − p.
  const double kSqrt2Pi = 2.50662827463100050242;
  if (p < 0.5) {
    const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
    const double u = e * kSqrt2Pi * std::exp(x * x / 2);
    x = x - u / (1 + x * u / 2);
  } else {
    const double e = 0.5 * std::erfc(x / std::sqrt(2.0)) - (1 - p);
    const double u = -e * kSqrt2Pi * std::exp(x * x / 2);
    x = x - u / (1 + x * u / 2);
  }
  return x;
}

double normalTwoSidedP(double z) {
  return std::erfc(std::fabs(z) / std::sqrt(2.0));
}

double studentTwoSidedP(double t, double nu) {
  if (std::isnan(t) || std::isnan(nu)) return std::numeric_limits<double>::quiet_NaN();
  if (!(nu < 1e7)) return normalTwoSidedP(t);
  if (std::isinf(t)) return 0;
  return incompleteBeta(nu / 2, 0.5, nu / (nu + t * t));
}

double studentTwoSidedCritical(double p, double nu) {
  if (!(p > 0)) return std::numeric_limits<double>::infinity();
  if (!(p < 1)) return 0;
  if (!(nu < 1e7)) return -normalQuantile(p / 2);
  double lo = 0, hi = std::max(1.0, -normalQuantile(p / 2));
  while (studentTwoSidedP(hi, nu) > p && hi < 1e300) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (studentTwoSidedP(mid, nu) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double perTestLevel(double alpha, double m, Correction correction) {
  if (m <= 1) return alpha;
  if (correction == Correction::Bonferroni) return alpha / m;
  return -std::expm1(std::log1p(-alpha) / m);
}

double familyCriticalZ(double alpha, double m, Correction correction) {
  return -normalQuantile(perTestLevel(alpha, m, correction) / 2);
}

double binomialUpperTail(double k, double m, double p) {
  if (k <= 0) return 1;
  if (k > m) return 0;
  return incompleteBeta(k, m - k + 1, p);
}

double perTestLevelAllowing(double alpha, double m, double allowed, Correction correction) {
  allowed = std::max(0.0, std::floor(allowed));
  if (allowed == 0 || m <= 1) return perTestLevel(alpha, m, correction);
  if (allowed >= m) return 1;
  if (correction == Correction::Bonferroni) return std::min(1.0, alpha * (allowed + 1) / m);
  // The tail rises monotonically in p: bisect on log p.
  double lo = std::log(perTestLevel(alpha, m, correction)), hi = 0;
  for (int i = 0; i < 200 && hi - lo > 1e-13; ++i) {
    const double mid = 0.5 * (lo + hi);
    (binomialUpperTail(allowed + 1, m, std::exp(mid)) > alpha ? hi : lo) = mid;
  }
  return std::exp(lo);
}

}  // namespace relief::regress
