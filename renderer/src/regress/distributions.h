// Tail probabilities and critical values of the normal and Student-t distributions, and the
// multiple-comparison corrections `relief regress` uses (regress/statistics.h).
//
// Why here and not a library: Debian's toolchain has no statistics package for C++ that the
// project already depends on, and the regression test needs only these few functions. They are
// checked against published values in tests/regress/statistics_test.cpp.
#pragma once

namespace relief::regress {

// Φ⁻¹(p), the standard normal quantile, for p in (0, 1): Acklam's rational approximation
// refined by one Halley step on erfc, so the relative error is ~1e-15 even at p = 1e-300.
double normalQuantile(double p);

// P(|Z| > z) for a standard normal Z.
double normalTwoSidedP(double z);

// P(|T| > t) for Student's t with nu degrees of freedom (nu may be fractional, as from the
// Welch–Satterthwaite formula); nu = +inf or > 1e7 gives the normal value.
double studentTwoSidedP(double t, double nu);

// The t > 0 with P(|T_nu| > t) = p (bisection on studentTwoSidedP; exact to ~1e-12).
double studentTwoSidedCritical(double p, double nu);

// Family-wise error control over m tests at level alpha.
//   Šidák:      per-test level 1 − (1 − α)^(1/m)  (exact for independent tests; for two-sided
//               tests of jointly normal statistics it holds whatever their correlation)
//   Bonferroni: per-test level α / m            (any dependence; slightly more conservative)
enum class Correction { Sidak, Bonferroni };
double perTestLevel(double alpha, double m, Correction correction);

// Two-sided normal critical value for m tests at family-wise level alpha.
double familyCriticalZ(double alpha, double m, Correction correction);

// P(X >= k) for X ~ Binomial(m, p) (the regularised incomplete beta I_p(k, m − k + 1)).
double binomialUpperTail(double k, double m, double p);

// The per-test level p for a family of m tests that fails when MORE than `allowed` of them
// reject, so that the family's false-positive rate is at most alpha:
//   Šidák:      independent tests: the p with P(Binomial(m, p) > allowed) = alpha (any tests
//               with rejection probabilities <= p and independent are dominated by it);
//   Bonferroni: any dependence: Markov's inequality, p = alpha·(allowed + 1) / m.
// allowed = 0 gives perTestLevel(alpha, m, correction) exactly.
double perTestLevelAllowing(double alpha, double m, double allowed, Correction correction);

}  // namespace relief::regress
