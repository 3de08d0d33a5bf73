#pragma once
// The run-folder files of the map (docs/architecture.md §10): map_poses.txt, loops.csv, trace.csv
// and codes.csv, with writers for the service and readers for the report.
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
// [CameraFromPlanar(map pose).linear() * tilt | (-y, -z, x)]: VO's pose when there is no closure.
std::vector<Eigen::Isometry3d> MapPosesCamera(const ExperienceMap& map);
void WriteMapPoses(const std::string& path, const ExperienceMap& map);

// ---- loops.csv: one loop link per line (vertex -> matched_vertex, link_* its delta) ----
inline constexpr const char* kLoopsHeader =
    "frame,matched_frame,vertex,matched_vertex,vertex_frame,view_frame,link_dx,link_dy,link_dyaw,"
    "link_dz,inliers,source";
void WriteLoopsCsv(const std::string& path, const std::vector<LoopEvent>& loops);

// ---- bvc_gate.csv: every BVC match the drift gate checked (ExpMapOptions::bvc_gate_m) ----
inline constexpr const char* kBoundaryGateHeader =
    "frame,match_frame,relative_yaw,error_m,chain_m,tolerance_m,refused";
void WriteBoundaryGateCsv(const std::string& path, const std::vector<BoundaryGateCheck>& checks);
/// Overlap is not stored. source: view | bvc. Also reads the older files without source (view)
/// and the oldest frame,matched_frame,vertex,matched_vertex ones.
std::vector<LoopEvent> ReadLoopsCsv(const std::string& path);

// ---- trace.csv ----
inline constexpr const char* kTraceHeader =
    "frame,hd_heading,hd_omega,view_id,view_novel,grid0_px,grid0_py,grid1_px,grid1_py,grid2_px,"
    "grid2_py,dg_active,vertex,view_verified,view_frame,view_inliers,view_x,view_y,view_yaw,"
    "view_dz,view_sigma_xy,view_sigma_yaw,hd_calibrated,grid_calibrated,bvc_matched,bvc_frame,"
    "bvc_x,bvc_y,bvc_yaw,bvc_dz";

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
  // The view's verification and its planar measurement (PlanarFromView), written with all
  // digits: the replay rebuilds the map's view input from them exactly.
  bool view_verified = false;
  std::uint64_t view_frame = 0;  ///< frame that created the view
  std::uint32_t view_inliers = 0;
  double view_x = 0.0, view_y = 0.0, view_yaw = 0.0, view_dz = 0.0;
  double view_sigma_xy = 0.0, view_sigma_yaw = 0.0;
  bool hd_calibrated = false;
  int grid_calibrated = 0;  ///< grid modules that were calibrated on this frame
  /// The BVC region's recognition of the frame (columns bvc_*; all digits, for the replay).
  BoundaryMatch bvc;
};
// A row from one frame's inputs and result; `grids` in module order (missing modules give 0).
TraceRow MakeTraceRow(const FrameResult& result, const HdState& hd, const ViewActivation& view,
                      const PlaceCode& code, const std::vector<GridState>& grids,
                      const BoundaryMatch& boundary);
std::string FormatTraceRow(const TraceRow& row);
// The map's view input of a recorded row: the ViewActivation (T_view_cur from x, y, yaw, dz;
// covariance diagonal from the sigmas) and the exact measurement ExperienceMap::Step uses.
ViewActivation ViewFromTraceRow(const TraceRow& row);
PlanarViewMeasurement MeasurementFromTraceRow(const TraceRow& row);
BoundaryMatch BoundaryFromTraceRow(const TraceRow& row);
void WriteTraceCsv(const std::string& path, const std::vector<TraceRow>& rows);
/// Also reads the older 24-column files (no BVC match) and 13-column ones (the view and
/// calibration columns are then zero).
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
  // Continues `path` after its first `keep_bytes` bytes (a resumed run; the rest, written after
  // the checkpoint, goes). Throws when the file is shorter.
  CsvStream(const std::string& path, std::uint64_t keep_bytes);
  void WriteLine(const std::string& line);
  void Flush() { out_.flush(); }

 private:
  std::string path_;
  std::ofstream out_;
};

}  // namespace cogmap::expmap
