#pragma once
// Idealised grid sheets for tests and evaluation while no attractor network is in the loop:
// a k x k lattice of Gaussian bumps on the n x n neural torus whose phase is the true position
// divided by the module spacing (shifting the position by one spacing moves the lattice by one
// lattice cell, 2 pi / k).
#include <cogmap/core/types.h>

#include <vector>

namespace cogmap::dg {

struct IdealGridOptions {
  std::vector<double> spacings{20.24, 28.33, 39.63};  ///< m, measured module spacings
  int side = 20;                                      ///< n_theta
  int k = 2;                                          ///< bumps per axis
  double orientation = 0.0;   ///< rad, lattice axes in the planar world frame
  double sigma_cells = 0.17;  ///< bump std-dev as a fraction of the lattice cell
  double amplitude = 1.0;     ///< peak value
};

// Sheets of all modules at planar position (x, y).
std::vector<GridState> IdealGridStates(const IdealGridOptions& o, double x, double y,
                                       std::uint64_t frame_seq = 0, std::int64_t t_ns = 0);

}  // namespace cogmap::dg
