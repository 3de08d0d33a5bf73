#pragma once
// Neural snapshots like the paper's Fig. 4, drawn from the topics' arrays: HD activity
// (nu x theta), the grid sheets and the place code (a sheet of dg.n_cells) of one frame.
#include <cogmap/core/types.h>

#include <string>
#include <vector>

namespace cogmap::services {

void WriteNeuralSnapshot(const std::string& path, const HdState& hd,
                         const std::vector<GridState>& grids, const PlaceCode& code);

}  // namespace cogmap::services
