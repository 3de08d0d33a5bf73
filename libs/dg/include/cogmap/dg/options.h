#pragma once
// Options of the model dentate gyrus (grid cells -> sparse place code), after the paper's
// "Model from Grid Cells to Dentate Gyrus Granule Cells", plus the fly-hash baseline
// (Dasgupta et al., Science 2017) that the paper compares its code against.
#include <cogmap/config/reader.h>

#include <cstdint>
#include <string>

namespace cogmap::dg {

struct FlyHashOptions {
  int connections = 120;  ///< grid inputs sampled (binary weight 1) by each granule cell
  int winners = 0;        ///< active cells after winner-take-all; 0 = from sparsity (see below)
};
void ReadOptions(config::Reader& r, FlyHashOptions* o);

enum class DgImpl { kLearned, kFlyhash };
// Spellings of dg.impl, of --impl and of PlaceCode.impl.
inline const config::EnumNames<DgImpl>& DgImplNames() {
  static const config::EnumNames<DgImpl> names = {{"learned", DgImpl::kLearned},
                                                  {"flyhash", DgImpl::kFlyhash}};
  return names;
}
inline std::string ImplName(DgImpl impl) { return config::NameOf(impl, DgImplNames()); }

struct DgOptions {
  DgImpl impl = DgImpl::kLearned;  ///< learned (paper: threshold-linear + Hebbian) | flyhash
  int n_cells = 6400;              ///< M, granule cells
  int n_modules = 3;               ///< grid modules joined per frame
  int n_inputs = 1200;             ///< N, total grid units (n_modules sheets of 20x20)
  double sparsity = 0.005;         ///< a: target mean activity and target <p>^2/<p^2>
  double learning_rate = 1e-6;     ///< epsilon of the competitive Hebbian rule (paper: 1e-6)
  bool learning = true;            ///< false: frozen weights (localisation in a saved map)
  std::uint64_t seed = 1;          ///< initial weights U[0,1] / fly-hash connections
  FlyHashOptions flyhash;          ///< used when impl = flyhash
};
void ReadOptions(config::Reader& r, DgOptions* o);

// Winners of the fly hash: flyhash.winners, or when 0 the active count that a threshold-linear
// code with sparsity a has on Gaussian-distributed inputs (see ExpectedActiveFraction).
int FlyHashWinners(const DgOptions& o);

// Fraction of cells above threshold when the inputs are Gaussian and the threshold-linear code
// has Treves-Rolls sparsity a (solved by bisection on the closed-form moments; called once).
double ExpectedActiveFraction(double a);

}  // namespace cogmap::dg
