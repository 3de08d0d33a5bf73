#pragma once
// The BVC region's run-folder files: bvc.csv, every registration of a stored frame (the inputs
// of the acceptance thresholds, so the report can sweep them), and bvc_codes.csv, the stored
// BVC populations (the report's firing-rate maps). Writers for the service, readers for the
// report.
#include <cogmap/bvc/bvc_cells.h>

#include <cstdint>
#include <string>
#include <vector>

namespace cogmap::bvc {

// ---- bvc.csv: one row per registration of a stored frame; a stored frame without a candidate
// has one row with candidate -1 (a query the retrieval had nothing for) ----
inline constexpr const char* kBvcHeader =
    "frame,candidate,key_distance,similarity,fitness,margin,rms_m,x,y,yaw,accepted,along_yaw,"
    "sigma_along_m,sigma_across_m";
/// The header of files written before the registration's uncertainty (still read; 0 there).
inline constexpr const char* kBvcHeaderV1 =
    "frame,candidate,key_distance,similarity,fitness,margin,rms_m,x,y,yaw,accepted";
struct BvcRow {
  std::uint64_t frame = 0;
  std::int64_t candidate = -1;  ///< the candidate's frame (-1: none registered)
  BvcAttempt attempt;           ///< frame_seq = candidate (when >= 0)
};
// The rows of one activation (none unless a code was stored or a registration was tried).
std::vector<BvcRow> RowsOf(const BvcActivation& a);
std::string FormatBvcRow(const BvcRow& row);
// Throws std::runtime_error naming the file and line on unreadable input.
std::vector<BvcRow> ReadBvcCsv(const std::string& path);

// ---- bvc_codes.csv: frame,n_directions,n_distances,rates ([dir][dist], space separated) ----
inline constexpr const char* kBvcCodesHeader = "frame,n_directions,n_distances,rates";
struct BvcCodeRow {
  std::uint64_t frame = 0;
  int n_directions = 0, n_distances = 0;
  std::vector<float> rates;  ///< rates[dir * n_distances + dist]
};
std::string FormatBvcCodeRow(const BvcActivation& a);  ///< of a stored activation
std::vector<BvcCodeRow> ReadBvcCodesCsv(const std::string& path);

}  // namespace cogmap::bvc
