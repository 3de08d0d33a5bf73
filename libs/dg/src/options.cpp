#include "cogmap/dg/options.h"

#include <algorithm>
#include <cmath>

namespace cogmap::dg {

void ReadOptions(config::Reader& r, FlyHashOptions* o) {
  r.Get("connections", &o->connections, 1, 100000);
  r.Get("winners", &o->winners, 0, 1000000);
}

void ReadOptions(config::Reader& r, DgOptions* o) {
  r.GetEnum("impl", &o->impl, DgImplNames());
  r.Get("n_cells", &o->n_cells, 1, 1000000);
  r.Get("n_modules", &o->n_modules, 1, 16);
  r.Get("n_inputs", &o->n_inputs, 1, 100000);
  r.Get("sparsity", &o->sparsity, 1e-5, 1.0);
  r.Get("learning_rate", &o->learning_rate, 0.0, 1.0);
  r.Get("learning", &o->learning);
  r.Get("seed", &o->seed);
  config::Reader fly = r.Child("flyhash");
  ReadOptions(fly, &o->flyhash);
  if (o->flyhash.connections > o->n_inputs) {
    r.Fail("flyhash", "flyhash.connections must not exceed n_inputs");
  }
  if (o->flyhash.winners > o->n_cells) r.Fail("flyhash", "flyhash.winners must not exceed n_cells");
}

namespace {
// Moments of (z - d)+ for a standard normal z.
double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
double GaussPdf(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2.0 * M_PI); }
double TailSparsity(double d) {
  const double tail = 1.0 - Phi(d);
  const double m1 = GaussPdf(d) - d * tail;
  const double m2 = (1.0 + d * d) * tail - d * GaussPdf(d);
  return m1 * m1 / m2;
}
}  // namespace

double ExpectedActiveFraction(double a) {
  // TailSparsity decreases monotonically from ~1 (d -> -inf) to 0 (d -> +inf).
  double lo = -10.0, hi = 10.0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (TailSparsity(mid) > a ? lo : hi) = mid;
  }
  return 1.0 - Phi(0.5 * (lo + hi));
}

int FlyHashWinners(const DgOptions& o) {
  if (o.flyhash.winners > 0) return o.flyhash.winners;
  const int k = static_cast<int>(std::lround(ExpectedActiveFraction(o.sparsity) * o.n_cells));
  return std::clamp(k, 1, o.n_cells);
}

}  // namespace cogmap::dg
