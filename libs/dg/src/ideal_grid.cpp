#include "cogmap/dg/ideal_grid.h"

#include <cmath>

namespace cogmap::dg {

namespace {
// Signed distance to the nearest lattice image, in units of the lattice cell: (-0.5, 0.5].
double WrapCell(double d) { return d - std::round(d); }
}  // namespace

std::vector<GridState> IdealGridStates(const IdealGridOptions& o, double x, double y,
                                       std::uint64_t frame_seq, std::int64_t t_ns) {
  const double c = std::cos(o.orientation), s = std::sin(o.orientation);
  const double u = c * x + s * y, v = -s * x + c * y;           // position in lattice axes
  const double cell_units = static_cast<double>(o.side) / o.k;  // neurons per lattice cell
  std::vector<GridState> out;
  for (std::size_t mod = 0; mod < o.spacings.size(); ++mod) {
    GridState g;
    g.frame_seq = frame_seq;
    g.t_ns = t_ns;
    g.module = static_cast<int>(mod);
    g.n_theta = o.side;
    g.n_nu = 0;
    // Lattice phase in cells; the neural phase on the 2 pi torus is 2 pi (phase / k).
    const double px = u / o.spacings[mod], py = v / o.spacings[mod];
    g.phase_x = std::fmod(2.0 * M_PI * (px - std::floor(px)) / o.k, 2.0 * M_PI / o.k);
    g.phase_y = std::fmod(2.0 * M_PI * (py - std::floor(py)) / o.k, 2.0 * M_PI / o.k);
    g.sheet.resize(o.side * o.side);
    for (int ty = 0; ty < o.side; ++ty) {
      const double dy = WrapCell(ty / cell_units - py);
      for (int tx = 0; tx < o.side; ++tx) {
        const double dx = WrapCell(tx / cell_units - px);
        const double r2 = (dx * dx + dy * dy) / (o.sigma_cells * o.sigma_cells);
        g.sheet[ty * o.side + tx] = static_cast<float>(o.amplitude * std::exp(-0.5 * r2));
      }
    }
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace cogmap::dg
