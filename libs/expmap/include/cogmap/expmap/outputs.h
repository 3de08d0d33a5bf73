#pragma once
// The run-folder files of the map (DESIGN.md §3): map_poses.txt, loops.csv, trace.csv and
// codes.csv, with writers for the service and readers for the report.
#include <cogmap/core/types.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "cogmap/expmap/experience_map.h"

namespace cogmap::expmap {

class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ---- map_poses.txt: every frame's pose in the final map, KITTI 3x4, camera-0 frame ----
std::vector<Eigen::Isometry3d> MapPosesCamera(const ExperienceMap& map);
void WriteMapPoses(const std::string& path, const ExperienceMap& map);

// ---- loops.csv: frame,matched_frame,vertex,matched_vertex ----
void WriteLoopsCsv(const std::string& path, const std::vector<LoopEvent>& loops);
std::vector<LoopEvent> ReadLoopsCsv(const std::string& path);  ///< overlap is not stored

// ---- trace.csv ----
inline constexpr const char* kTraceHeader =
    "frame,hd_heading,hd_omega,view_id,view_novel,grid0_px,grid0_py,grid1_px,grid1_py,grid2_px,"
    "grid2_py,dg_active,vertex";

struct TraceRow {
  std::uint64_t frame = 0;
  double hd_heading = 0.0;  ///< rad
  double hd_omega = 0.0;    ///< rad/s
  std::uint32_t view_id = 0;
  bool view_novel = false;
  std::array<double, 3> grid_px{};  ///< rad, lattice phase of module 0..2
  std::array<double, 3> grid_py{};
  int dg_active = 0;         ///< active place units
  std::int64_t vertex = -1;  ///< experience-map vertex of the frame (-1: none)
};
// A row from one frame's inputs and result; `grids` in module order (missing modules give 0).
TraceRow MakeTraceRow(const FrameResult& result, const HdState& hd, const ViewActivation& view,
                      const PlaceCode& code, const std::vector<GridState>& grids);
std::string FormatTraceRow(const TraceRow& row);
void WriteTraceCsv(const std::string& path, const std::vector<TraceRow>& rows);
std::vector<TraceRow> ReadTraceCsv(const std::string& path);

// ---- codes.csv: frame,ids (space separated) ----
struct CodeRow {
  std::uint64_t frame = 0;
  std::vector<std::uint32_t> ids;
};
std::string FormatCodeRow(const CodeRow& row);
void WriteCodesCsv(const std::string& path, const std::vector<CodeRow>& rows);
std::vector<CodeRow> ReadCodesCsv(const std::string& path);

// Streams a CSV file line by line (the service writes one row per frame).
class CsvStream {
 public:
  CsvStream(const std::string& path, const std::string& header);
  void WriteLine(const std::string& line);
  void Flush() { out_.flush(); }

 private:
  std::string path_;
  std::ofstream out_;
};

}  // namespace cogmap::expmap
