#include "slmsim/analytic/eagar_tsai.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "slmsim/core/error.hpp"

namespace slmsim::analytic {

namespace {

// Gauss–Kronrod 7/15 nodes and weights (Piessens et al., QUADPACK, 1983).
constexpr std::array<double, 8> kXgk = {
    0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
    0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
    0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
    0.207784955007898467600689403773245, 0.0};
constexpr std::array<double, 8> kWgk = {
    0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
    0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
    0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
    0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
constexpr std::array<double, 4> kWg = {
    0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
    0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

struct Piece {
  double a, b, value, error;
};

template <class F>
Piece gauss_kronrod(const F& f, double a, double b) {
  const double c = 0.5 * (a + b), h = 0.5 * (b - a);
  const double fc = f(c);
  double k = kWgk[7] * fc, g = kWg[3] * fc;
  for (int j = 0; j < 7; ++j) {
    const double x = h * kXgk[j];
    const double s = f(c - x) + f(c + x);
    k += kWgk[j] * s;
    if (j % 2 == 1) g += kWg[j / 2] * s;
  }
  return {a, b, k * h, std::abs((k - g) * h)};
}

// Adaptive bisection of the piece with the largest error over several starting ranges, until the
// summed error is at most tol × |sum|.
template <class F>
QuadratureResult integrate(const F& f, const std::vector<std::pair<double, double>>& ranges, int splits,
                           double tol) {
  std::vector<Piece> pieces;
  for (const auto& [a, b] : ranges)
    for (int i = 0; i < splits; ++i)
      pieces.push_back(gauss_kronrod(f, a + (b - a) * i / splits, a + (b - a) * (i + 1) / splits));
  QuadratureResult r;
  for (int iter = 0; iter < 4000; ++iter) {
    double value = 0.0, error = 0.0;
    std::size_t worst = 0;
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      value += pieces[i].value;
      error += pieces[i].error;
      if (pieces[i].error > pieces[worst].error) worst = i;
    }
    r = {value, error, static_cast<int>(pieces.size()), error <= tol * std::abs(value) || error == 0.0};
    if (r.converged) return r;
    const Piece p = pieces[worst];
    const double m = 0.5 * (p.a + p.b);
    if (!(m > p.a && m < p.b)) return r;  // cannot split further
    pieces[worst] = gauss_kronrod(f, p.a, m);
    pieces.push_back(gauss_kronrod(f, m, p.b));
  }
  return r;
}

// Largest of f on [a, b]: sampled at n + 1 points, then golden-section search around the best one.
template <class F>
std::pair<double, double> maximise(const F& f, double a, double b, int n, double tol) {
  double best_x = a, best = f(a);
  const double step = (b - a) / n;
  for (int i = 1; i <= n; ++i) {
    const double x = a + step * i, v = f(x);
    if (v > best) {
      best = v;
      best_x = x;
    }
  }
  double lo = std::max(a, best_x - step), hi = std::min(b, best_x + step);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  while (hi - lo > tol) {
    if (f1 < f2) {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = f(x2);
    } else {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = f(x1);
    }
  }
  const double x = 0.5 * (lo + hi), v = f(x);
  return v >= best ? std::pair{x, v} : std::pair{best_x, best};
}

// Root of f in [a, b] with f(a) > 0 > f(b) (Illinois regula falsi), to |b − a| ≤ tol.
template <class F>
double root(const F& f, double a, double b, double fa, double fb, double tol) {
  int side = 0;
  for (int i = 0; i < 200 && std::abs(b - a) > tol; ++i) {
    double c = (a * fb - b * fa) / (fb - fa);
    if (!(c > std::min(a, b) && c < std::max(a, b))) c = 0.5 * (a + b);
    const double fc = f(c);
    if (fc == 0.0) return c;
    if ((fc > 0) == (fa > 0)) {
      a = c;
      fa = fc;
      if (side == -1) fb *= 0.5;
      side = -1;
    } else {
      b = c;
      fb = fc;
      if (side == 1) fa *= 0.5;
      side = 1;
    }
  }
  return 0.5 * (a + b);
}

// From x0 (f(x0) > 0) in direction dir with first step h: the first x where f ≤ 0, and the root.
template <class F>
double root_outward(const F& f, double x0, double f0, double dir, double h, double tol) {
  double a = x0, fa = f0;
  for (int k = 0; k < 80; ++k) {
    const double b = x0 + dir * h, fb = f(b);
    if (fb <= 0.0) return root(f, a, b, fa, fb, tol);
    a = b;
    fa = fb;
    h *= 2.0;
  }
  throw Error("eagar_tsai_melt_pool: no end of the melt pool found (is T_m above the ambient temperature?)");
}

}  // namespace

double eagar_tsai_temperature(const EagarTsaiParameters& p, double xi, double y, double z,
                              double relative_tolerance, QuadratureResult* report) {
  require(p.conductivity > 0 && p.diffusivity > 0 && p.speed >= 0 && p.sigma >= 0 && z >= 0,
          "eagar_tsai_temperature: need k > 0, α > 0, v ≥ 0, σ ≥ 0 and a depth z ≥ 0");
  const double a = p.diffusivity, v = p.speed, s2 = p.sigma * p.sigma;
  const double r2 = xi * xi + y * y + z * z;
  require(s2 > 0 || r2 > 0, "eagar_tsai_temperature: a point source needs a point away from it");
  // Integrand in s (t = s²): 2/(2α s² + σ²) exp(−[(ξ + v s²)² + y²]/(4α s² + 2σ²) − z²/(4α s²)).
  const auto f = [&](double s) {
    const double t = s * s;
    if (t == 0.0 && (s2 == 0.0 || z > 0.0)) return 0.0;
    const double d = 4.0 * a * t + 2.0 * s2, e = xi + v * t;
    double ex = -(e * e + y * y) / d;
    if (z > 0.0) ex -= z * z / (4.0 * a * t);
    return 2.0 / (2.0 * a * t + s2) * std::exp(ex);
  };
  // Split where the integrand is large: the time the beam took from the point (behind it), or the
  // diffusion time over the distance and the spot.
  const double t_adv = (v > 0.0 && xi < 0.0) ? -xi / v : 0.0;
  const double sc = std::sqrt(std::max(t_adv, (r2 + s2) / (4.0 * a)));
  const auto g = [&](double u) { return u <= 0.0 ? 0.0 : f(sc / u) * sc / (u * u); };
  // A finite duration cuts the integral at s_end = √duration (u ≥ s_c/s_end on the second part).
  require(p.duration > 0, "eagar_tsai_temperature: the duration must be positive");
  const double s_end = std::sqrt(p.duration);
  const QuadratureResult lo = integrate(f, {{0.0, std::min(sc, s_end)}}, 16, 0.25 * relative_tolerance);
  const QuadratureResult hi = s_end > sc ? integrate(g, {{sc / s_end, 1.0}}, 16, 0.25 * relative_tolerance)
                                         : QuadratureResult{0.0, 0.0, 0, true};
  const double rho_c = p.conductivity / a;
  const double prefactor = p.power / (std::numbers::pi * rho_c * std::sqrt(4.0 * std::numbers::pi * a));
  if (report)
    *report = {prefactor * (lo.value + hi.value), prefactor * (lo.error + hi.error),
               lo.intervals + hi.intervals, lo.converged && hi.converged};
  return p.ambient + prefactor * (lo.value + hi.value);
}

double rosenthal_temperature(const EagarTsaiParameters& p, double xi, double y, double z) {
  const double r = std::sqrt(xi * xi + y * y + z * z);
  return p.ambient + p.power / (2.0 * std::numbers::pi * p.conductivity * r) *
                         std::exp(-p.speed * (r + xi) / (2.0 * p.diffusivity));
}

double stationary_gaussian_axis_temperature(const EagarTsaiParameters& p, double z) {
  const double x = z / (std::numbers::sqrt2 * p.sigma);
  // erfcx(x) = exp(x²) erfc(x); the product form is accurate for the moderate x of the tests.
  const double erfcx = std::exp(x * x) * std::erfc(x);
  return p.ambient + p.power / (2.0 * std::sqrt(2.0 * std::numbers::pi) * p.conductivity * p.sigma) * erfcx;
}

MeltPool eagar_tsai_melt_pool(const EagarTsaiParameters& p, double tm, double tol) {
  require(p.sigma > 0, "eagar_tsai_melt_pool: needs σ > 0 (a point source melts an infinite peak)");
  if (tol <= 0.0) tol = p.sigma * 1e-7;
  const double rtol = 1e-11;
  const auto excess = [&](double xi, double y, double z) {
    return eagar_tsai_temperature(p, xi, y, z, rtol) - tm;
  };
  MeltPool m;
  const double s = p.sigma;
  // The axis peak lies within a few σ behind the beam centre (at the centre for v = 0).
  const auto [peak_x, peak] = maximise([&](double x) { return excess(x, 0, 0); }, -8.0 * s, 2.0 * s, 40, tol);
  m.peak_at = peak_x;
  m.peak_temperature = peak + tm;
  if (peak <= 0.0) return m;
  m.melted = true;
  const auto axis = [&](double x) { return excess(x, 0, 0); };
  const double front = root_outward(axis, peak_x, peak, +1.0, 0.5 * s, tol);
  const double rear = root_outward(axis, peak_x, peak, -1.0, 0.5 * s, tol);
  // Half width at ξ on the surface, depth at ξ on y = 0 (0 outside the pool).
  const auto half_width = [&](double x) {
    const double e0 = excess(x, 0, 0);
    if (e0 <= 0.0) return 0.0;
    return root_outward([&](double y) { return excess(x, y, 0); }, 0.0, e0, +1.0, 0.5 * s, tol);
  };
  const auto depth = [&](double x) {
    const double e0 = excess(x, 0, 0);
    if (e0 <= 0.0) return 0.0;
    return root_outward([&](double z) { return excess(x, 0, z); }, 0.0, e0, +1.0, 0.25 * s, tol);
  };
  m.extent = pool_extent(front, rear, maximise(half_width, rear, front, 48, tol),
                         maximise(depth, rear, front, 48, tol));
  return m;
}

}  // namespace slmsim::analytic
