// cogmap-mapfile: assembles map.pb from the region checkpoints a run leaves in OUT/state (every
// region's own part, as it serialised it, plus an "info" note), or prints the parts of an
// existing map.pb (--info; map.pb files of the format before the state container load too).
#include <cogmap/services/checkpoint.h>
#include <cogmap/state/container.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <optional>

using namespace cogmap;

namespace {

constexpr char kInfoPart[] = "info";

// Every region part of every checkpoint in `dir` (with `frame`: of every recovery checkpoint
// taken after that frame, dir/recovery/PART.FRAME.ckpt); the experience map's is required.
state::Container Assemble(const std::string& dir, const std::string& out,
                          std::optional<std::uint64_t> frame) {
  state::Container map(out);
  const std::string suffix = frame ? "." + std::to_string(*frame) + ".ckpt" : ".ckpt";
  for (const auto& entry : std::filesystem::directory_iterator(frame ? dir + "/recovery" : dir)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= suffix.size() ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    const state::Container ckpt = state::Load(entry.path().string());
    for (const auto& [part, bytes] : ckpt.parts()) {
      if (part == services::kLastFramePart || part == services::kRunPart) continue;
      if (part == kInfoPart || map.Has(part)) {
        throw state::StateError(ckpt.origin() + ": part '" + part + "' is reserved or repeated");
      }
      map.Put(part, bytes);
    }
  }
  if (!map.Has("expmap")) {
    throw state::StateError(dir + ": no checkpoint of the experience map (" +
                            (frame ? "recovery/expmap" : "expmap") + suffix + ")");
  }
  return map;
}

void PrintInfo(const std::string& path) {
  const state::Container map = state::Load(path);
  std::cout << path << ":";
  const char* sep = " ";
  for (const auto& [part, bytes] : map.parts()) {
    if (part == kInfoPart) continue;
    std::cout << sep << part << " " << bytes.size() << " B";
    sep = ", ";
  }
  std::cout << "; info: " << (map.Has(kInfoPart) ? map.Get(kInfoPart) : "") << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string state_dir, out, info_file, note;
  std::int64_t frame = -1;
  CLI::App app{"cogmap-mapfile: assemble or inspect map.pb"};
  app.add_option("--state-dir", state_dir, "run's state folder (OUT/state)");
  app.add_option("--out", out, "map.pb to write");
  app.add_option("--info", info_file, "print the parts of this map.pb and exit");
  app.add_option("--note", note, "free text stored in the map (dataset, odometry source)");
  app.add_option("--recovery-frame", frame,
                 "assemble the recovery checkpoints taken after this frame (a run that stopped "
                 "on a death: every region's state at one frame)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    if (!info_file.empty()) {
      PrintInfo(info_file);
      return 0;
    }
    if (state_dir.empty() || out.empty()) {
      std::cerr << "cogmap-mapfile: --state-dir and --out are required (or --info FILE)\n";
      return 2;
    }
    state::Container map =
        Assemble(state_dir, out, frame >= 0 ? std::optional<std::uint64_t>(frame) : std::nullopt);
    map.Put(kInfoPart, note);
    state::Save(out, map);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cogmap-mapfile: " << e.what() << "\n";
    return 1;
  }
}
