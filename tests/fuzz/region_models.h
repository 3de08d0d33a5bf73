#pragma once
// The regions whose state a checkpoint or map.pb holds, built small (the parsers do not depend
// on the sizes; small states keep the fuzzer fast): shared by fuzz_region_state and the seed
// writer fuzz_seeds.
#include <cogmap/bvc/bvc_cells.h>
#include <cogmap/dg/dentate_gyrus.h>
#include <cogmap/expmap/experience_map.h>
#include <cogmap/grid/grid_module.h>
#include <cogmap/hd/hd_network.h>
#include <cogmap/localview/local_view_cells.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace cogmap::fuzz {

// One region's model behind its two state hooks.
struct RegionModel {
  std::string part;  ///< its name in map.pb and in the checkpoint
  std::function<std::string()> serialize;
  std::function<void(const std::string&)> deserialize;
};

inline hd::HdOptions SmallHd() {
  hd::HdOptions o;
  o.n_theta = 32;
  o.n_nu = 5;
  o.settle_time = 0.05;
  return o;
}

inline grid::GridOptions SmallGrid() {
  grid::GridOptions o;
  o.n_theta = 8;
  o.n_nu = 3;
  o.warmup = 0.02;
  return o;
}

inline dg::DgOptions SmallDg() {
  dg::DgOptions o;
  o.n_cells = 40;
  o.n_inputs = 3 * 8 * 8;
  return o;
}

template <typename Model>
RegionModel Wrap(const std::string& part, std::shared_ptr<Model> m) {
  return {part, [m] { return m->SerializeState(); },
          [m](const std::string& b) { m->DeserializeState(b); }};
}

// Fresh models in the order the fuzzer's first byte selects them.
inline std::vector<RegionModel> MakeRegionModels() {
  std::vector<RegionModel> r;
  r.push_back(Wrap("hd", std::make_shared<hd::HdNetwork>(SmallHd())));
  r.push_back(Wrap("grid0", std::make_shared<grid::GridModule>(SmallGrid(), 0)));
  r.push_back(Wrap("dg", std::make_shared<dg::DentateGyrus>(SmallDg())));
  r.push_back(Wrap("expmap", std::make_shared<expmap::ExperienceMap>()));
  auto lv = std::make_shared<localview::LocalViewCells>(localview::LocalViewOptions{});
  r.push_back({"localview", [lv] { return lv->SerializeState(); },
               [lv](const std::string& b) { lv->DeserializeState(b, /*new_session=*/true); }});
  r.push_back(Wrap("bvc", std::make_shared<bvc::BvcCells>(bvc::BvcOptions{})));
  return r;
}

}  // namespace cogmap::fuzz
