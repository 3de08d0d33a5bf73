// cogmap-mapfile: assembles map.pb from the region checkpoints a run leaves in OUT/state
// (experience map, HD, three grid modules, DG weights, view templates), or prints a summary of
// an existing map.pb (--info).
#include <cogmap/expmap/map_file.h>
#include <cogmap/services/checkpoint.h>

#include <CLI/CLI.hpp>
#include <iostream>

using namespace cogmap;

namespace {
std::string Part(const std::string& dir, const std::string& name, bool required) {
  auto c = services::ReadCheckpoint(services::CheckpointPath(dir, name));
  if (!c) {
    if (required) throw services::CheckpointError(dir + ": no checkpoint of region " + name);
    return "";
  }
  return c->state;
}
}  // namespace

int main(int argc, char** argv) {
  std::string state_dir, out, info_file, note;
  CLI::App app{"cogmap-mapfile: assemble or inspect map.pb"};
  app.add_option("--state-dir", state_dir, "run's state folder (OUT/state)");
  app.add_option("--out", out, "map.pb to write");
  app.add_option("--info", info_file, "print a summary of this map.pb and exit");
  app.add_option("--note", note, "free text stored in the map (dataset, odometry source)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (!info_file.empty()) {
      const auto m = expmap::LoadMapFile(info_file);
      std::cout << info_file << ": experience map " << m.map_state.size() << " B, hd "
                << m.hd_state.size() << " B, grid " << m.grid_state.size() << " modules, dg "
                << m.dg_state.size() << " B, localview " << m.localview_state.size()
                << " B; info: " << m.info << "\n";
      return 0;
    }
    if (state_dir.empty() || out.empty()) {
      std::cerr << "cogmap-mapfile: --state-dir and --out are required (or --info FILE)\n";
      return 2;
    }
    expmap::MapFileContents m;
    m.map_state = Part(state_dir, "expmap", true);
    m.hd_state = Part(state_dir, "hd", true);
    for (int i = 0; i < 3; ++i)
      m.grid_state.push_back(Part(state_dir, "grid" + std::to_string(i), true));
    m.dg_state = Part(state_dir, "dg", true);
    m.localview_state = Part(state_dir, "localview", true);
    m.info = note;
    expmap::SaveMapFile(out, m);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cogmap-mapfile: " << e.what() << "\n";
    return 1;
  }
}
