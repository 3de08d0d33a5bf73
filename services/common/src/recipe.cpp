#include "cogmap/services/recipe.h"

namespace cogmap::services {

FillResult FillModule(const msg::GridState& m, std::size_t count, ModuleSlots<GridState>* s) {
  if (m.grid_module() >= count) {
    return FillResult::Malformed("GridState: module index " + std::to_string(m.grid_module()) +
                                 " of " + std::to_string(count) + " modules");
  }
  if (s->slot.empty()) s->slot.resize(count);
  return FillSlot(m, &s->slot[m.grid_module()]);
}

}  // namespace cogmap::services
