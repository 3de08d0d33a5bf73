#pragma once
// Neural snapshots like the paper's Fig. 4, drawn from the topics' arrays: HD activity
// (nu x theta), the three grid sheets and the 80 x 80 place code of one frame.
#include <cogmap/core/types.h>

#include <string>
#include <vector>

namespace cogmap::services {

void WriteNeuralSnapshot(const std::string& path, const HdState& hd,
                         const std::vector<GridState>& grids, const PlaceCode& code);

}  // namespace cogmap::services
