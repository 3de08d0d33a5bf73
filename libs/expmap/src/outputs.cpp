#include "cogmap/expmap/outputs.h"

#include <cogmap/core/planar.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

namespace cogmap::expmap {
namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (const char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

[[noreturn]] void Bad(const std::string& path, int line, const std::string& why) {
  throw OutputError(path + ":" + std::to_string(line) + ": " + why);
}

double ToDouble(const std::string& s, const std::string& path, int line) {
  try {
    std::size_t pos = 0;
    const double v = std::stod(s, &pos);
    if (pos != s.size()) Bad(path, line, "not a number: '" + s + "'");
    return v;
  } catch (const std::logic_error&) {
    Bad(path, line, "not a number: '" + s + "'");
  }
}

long long ToInt(const std::string& s, const std::string& path, int line) {
  try {
    std::size_t pos = 0;
    const long long v = std::stoll(s, &pos);
    if (pos != s.size()) Bad(path, line, "not an integer: '" + s + "'");
    return v;
  } catch (const std::logic_error&) {
    Bad(path, line, "not an integer: '" + s + "'");
  }
}

std::size_t FieldCount(const std::string& header) {
  return static_cast<std::size_t>(std::count(header.begin(), header.end(), ',')) + 1;
}

// Reads a CSV whose header is one of `headers` (the current one first, then older ones); calls
// `row(fields, lineno, header_index)` for each data line.
template <typename F>
void ReadCsv(const std::string& path, const std::vector<std::string>& headers, F row) {
  std::ifstream in(path);
  if (!in) throw OutputError(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) {
    throw OutputError(path + ": empty file, expected header " + headers[0]);
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const auto h = std::find(headers.begin(), headers.end(), line);
  if (h == headers.end()) {
    throw OutputError(path + ":1: expected header '" + headers[0] + "', got '" + line + "'");
  }
  const auto which = static_cast<std::size_t>(h - headers.begin());
  const std::size_t fields = FieldCount(*h);
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line == "\r") continue;
    const auto f = SplitCsv(line);
    if (f.size() != fields) {
      Bad(path, lineno,
          "expected " + std::to_string(fields) + " fields, got " + std::to_string(f.size()));
    }
    row(f, lineno, which);
  }
}

constexpr const char* kLegacyLoopsHeader = "frame,matched_frame,vertex,matched_vertex";
constexpr const char* kViewLoopsHeader =
    "frame,matched_frame,vertex,matched_vertex,vertex_frame,view_frame,link_dx,link_dy,link_dyaw,"
    "link_dz,inliers";
constexpr const char* kViewTraceHeader =
    "frame,hd_heading,hd_omega,view_id,view_novel,grid0_px,grid0_py,grid1_px,grid1_py,grid2_px,"
    "grid2_py,dg_active,vertex,view_verified,view_frame,view_inliers,view_x,view_y,view_yaw,"
    "view_dz,view_sigma_xy,view_sigma_yaw,hd_calibrated,grid_calibrated";
constexpr const char* kLegacyTraceHeader =
    "frame,hd_heading,hd_omega,view_id,view_novel,grid0_px,grid0_py,grid1_px,grid1_py,grid2_px,"
    "grid2_py,dg_active,vertex";

std::ofstream OpenOut(const std::string& path) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw OutputError(path + ": cannot write");
  return out;
}

}  // namespace

std::vector<Eigen::Isometry3d> MapPosesCamera(const ExperienceMap& map) {
  const std::vector<ExperienceMap::FramePlacement> placements = map.FramePlacements();
  std::vector<Eigen::Isometry3d> out;
  out.reserve(placements.size());
  for (std::size_t i = 0; i < placements.size(); ++i) {
    out.push_back(CameraPose(placements[i].pose, placements[i].z, map.frames()[i].tilt));
  }
  return out;
}

void WriteMapPoses(const std::string& path, const ExperienceMap& map) {
  auto out = OpenOut(path);
  char buf[64];
  for (const Eigen::Isometry3d& T : MapPosesCamera(map)) {
    const Eigen::Matrix4d m = T.matrix();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) {
        std::snprintf(buf, sizeof(buf), "%s%.9e", (r || c) ? " " : "", m(r, c));
        out << buf;
      }
    }
    out << "\n";
  }
  if (!out) throw OutputError(path + ": write failed");
}

// A header, then one line per row as `format` prints it into a buffer.
template <typename Row, typename Format>
void WriteRowsCsv(const std::string& path, const char* header, const std::vector<Row>& rows,
                  Format format) {
  auto out = OpenOut(path);
  out << header << "\n";
  char buf[512];
  for (const Row& row : rows) {
    format(row, buf, sizeof(buf));
    out << buf << "\n";
  }
  if (!out) throw OutputError(path + ": write failed");
}

void WriteLoopsCsv(const std::string& path, const std::vector<LoopEvent>& loops) {
  WriteRowsCsv(path, kLoopsHeader, loops, [](const LoopEvent& e, char* buf, std::size_t n) {
    std::snprintf(buf, n, "%llu,%llu,%u,%u,%llu,%llu,%.17g,%.17g,%.17g,%.17g,%u,%s",
                  static_cast<unsigned long long>(e.frame),
                  static_cast<unsigned long long>(e.matched_frame), e.vertex, e.matched_vertex,
                  static_cast<unsigned long long>(e.vertex_frame),
                  static_cast<unsigned long long>(e.view_frame), e.link.x, e.link.y, e.link.yaw,
                  e.link_dz, e.inliers, e.source == LoopSource::kBoundary ? "bvc" : "view");
  });
}

void WriteBoundaryGateCsv(const std::string& path, const std::vector<BoundaryGateCheck>& checks) {
  WriteRowsCsv(path, kBoundaryGateHeader, checks,
               [](const BoundaryGateCheck& c, char* buf, std::size_t n) {
                 std::snprintf(buf, n, "%llu,%llu,%.6f,%.4f,%.2f,%.4f,%d",
                               static_cast<unsigned long long>(c.frame),
                               static_cast<unsigned long long>(c.match_frame), c.relative_yaw,
                               c.error_m, c.chain_m, c.tolerance_m, c.refused ? 1 : 0);
               });
}

std::vector<LoopEvent> ReadLoopsCsv(const std::string& path) {
  std::vector<LoopEvent> loops;
  ReadCsv(path, {kLoopsHeader, kViewLoopsHeader, kLegacyLoopsHeader},
          [&](const std::vector<std::string>& f, int line, std::size_t version) {
            const auto u = [&](int i) {
              return static_cast<std::uint64_t>(ToInt(f[i], path, line));
            };
            LoopEvent e;
            e.frame = u(0);
            e.matched_frame = u(1);
            e.vertex = static_cast<std::uint32_t>(u(2));
            e.matched_vertex = static_cast<std::uint32_t>(u(3));
            if (version < 2) {
              e.vertex_frame = u(4);
              e.view_frame = u(5);
              e.link = {ToDouble(f[6], path, line), ToDouble(f[7], path, line),
                        ToDouble(f[8], path, line)};
              e.link_dz = ToDouble(f[9], path, line);
              e.inliers = static_cast<std::uint32_t>(u(10));
            }
            if (version == 0) {
              if (f[11] != "view" && f[11] != "bvc") {
                Bad(path, line, "source '" + f[11] + "' is neither view nor bvc");
              }
              e.source = f[11] == "bvc" ? LoopSource::kBoundary : LoopSource::kView;
            }
            loops.push_back(e);
          });
  return loops;
}

TraceRow MakeTraceRow(const FrameResult& result, const HdState& hd, const ViewActivation& view,
                      const PlaceCode& code, const std::vector<GridState>& grids,
                      const BoundaryMatch& boundary) {
  TraceRow row;
  row.frame = result.frame_seq;
  row.hd_heading = hd.heading;
  row.hd_omega = hd.omega;
  row.view_id = view.view_id;
  row.view_novel = view.novel;
  for (const GridState& g : grids) {
    if (g.module < 0 || g.module > 2) continue;
    row.grid_px[static_cast<std::size_t>(g.module)] = g.phase_x;
    row.grid_py[static_cast<std::size_t>(g.module)] = g.phase_y;
  }
  row.dg_active = static_cast<int>(code.ids.size());
  row.vertex = result.vertex == kNoVertex ? -1 : static_cast<std::int64_t>(result.vertex);
  row.view_verified = view.verified;
  row.view_frame = view.view_frame_seq;
  row.view_inliers = view.inliers;
  const PlanarViewMeasurement m = PlanarFromView(view);
  row.view_x = m.x;
  row.view_y = m.y;
  row.view_yaw = m.yaw;
  row.view_dz = m.dz;
  row.view_sigma_xy = m.sigma_xy;
  row.view_sigma_yaw = m.sigma_yaw;
  row.hd_calibrated = hd.calibrated;
  for (const GridState& g : grids) row.grid_calibrated += g.calibrated ? 1 : 0;
  if (boundary.matched) row.bvc = boundary;
  row.bvc.frame_seq = result.frame_seq;
  return row;
}

std::string FormatTraceRow(const TraceRow& r) {
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "%llu,%.9g,%.9g,%u,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%lld,%d,%llu,%u,%.17g,%.17g,"
                "%.17g,%.17g,%.17g,%.17g,%d,%d,%d,%llu,%.17g,%.17g,%.17g,%.17g",
                static_cast<unsigned long long>(r.frame), r.hd_heading, r.hd_omega, r.view_id,
                r.view_novel ? 1 : 0, r.grid_px[0], r.grid_py[0], r.grid_px[1], r.grid_py[1],
                r.grid_px[2], r.grid_py[2], r.dg_active, static_cast<long long>(r.vertex),
                r.view_verified ? 1 : 0, static_cast<unsigned long long>(r.view_frame),
                r.view_inliers, r.view_x, r.view_y, r.view_yaw, r.view_dz, r.view_sigma_xy,
                r.view_sigma_yaw, r.hd_calibrated ? 1 : 0, r.grid_calibrated, r.bvc.matched ? 1 : 0,
                static_cast<unsigned long long>(r.bvc.match_frame_seq), r.bvc.x, r.bvc.y, r.bvc.yaw,
                r.bvc.dz);
  return buf;
}

ViewActivation ViewFromTraceRow(const TraceRow& r) {
  ViewActivation v;
  v.frame_seq = r.frame;
  v.view_id = r.view_id;
  v.novel = r.view_novel;
  v.verified = r.view_verified;
  v.view_frame_seq = r.view_frame;
  v.inliers = r.view_inliers;
  if (!r.view_verified) return v;
  v.T_view_cur = CameraFromPlanar({r.view_x, r.view_y, r.view_yaw});
  v.T_view_cur.translation().y() = -r.view_dz;
  const double sxy2 = r.view_sigma_xy * r.view_sigma_xy;
  const double syaw2 = r.view_sigma_yaw * r.view_sigma_yaw;
  v.covariance.diagonal() << sxy2, sxy2, sxy2, syaw2, syaw2, syaw2;
  return v;
}

PlanarViewMeasurement MeasurementFromTraceRow(const TraceRow& r) {
  PlanarViewMeasurement m;
  if (!r.view_verified) return m;
  m.x = r.view_x;
  m.y = r.view_y;
  m.yaw = r.view_yaw;
  m.dz = r.view_dz;
  m.sigma_xy = r.view_sigma_xy;
  m.sigma_yaw = r.view_sigma_yaw;
  return m;
}

BoundaryMatch BoundaryFromTraceRow(const TraceRow& r) {
  BoundaryMatch b = r.bvc;
  b.frame_seq = r.frame;
  return b;
}

void WriteTraceCsv(const std::string& path, const std::vector<TraceRow>& rows) {
  auto out = OpenOut(path);
  out << kTraceHeader << "\n";
  for (const TraceRow& r : rows) out << FormatTraceRow(r) << "\n";
}

std::vector<TraceRow> ReadTraceCsv(const std::string& path) {
  std::vector<TraceRow> rows;
  ReadCsv(path, {kTraceHeader, kViewTraceHeader, kLegacyTraceHeader},
          [&](const std::vector<std::string>& f, int line, std::size_t version) {
            const auto d = [&](int i) { return ToDouble(f[i], path, line); };
            const auto n = [&](int i) { return ToInt(f[i], path, line); };
            TraceRow r;
            r.frame = static_cast<std::uint64_t>(n(0));
            r.hd_heading = d(1);
            r.hd_omega = d(2);
            r.view_id = static_cast<std::uint32_t>(n(3));
            r.view_novel = n(4) != 0;
            for (int m = 0; m < 3; ++m) {
              r.grid_px[static_cast<std::size_t>(m)] = d(5 + 2 * m);
              r.grid_py[static_cast<std::size_t>(m)] = d(6 + 2 * m);
            }
            r.dg_active = static_cast<int>(n(11));
            r.vertex = n(12);
            if (version < 2) {
              r.view_verified = n(13) != 0;
              r.view_frame = static_cast<std::uint64_t>(n(14));
              r.view_inliers = static_cast<std::uint32_t>(n(15));
              r.view_x = d(16);
              r.view_y = d(17);
              r.view_yaw = d(18);
              r.view_dz = d(19);
              r.view_sigma_xy = d(20);
              r.view_sigma_yaw = d(21);
              r.hd_calibrated = n(22) != 0;
              r.grid_calibrated = static_cast<int>(n(23));
            }
            if (version == 0) {
              r.bvc.frame_seq = r.frame;
              r.bvc.matched = n(24) != 0;
              r.bvc.match_frame_seq = static_cast<std::uint64_t>(n(25));
              r.bvc.x = d(26);
              r.bvc.y = d(27);
              r.bvc.yaw = d(28);
              r.bvc.dz = d(29);
            }
            rows.push_back(r);
          });
  return rows;
}

std::string FormatCodeRow(const CodeRow& row) {
  std::string s = std::to_string(row.frame) + ",";
  for (std::size_t i = 0; i < row.ids.size(); ++i) {
    if (i) s += ' ';
    s += std::to_string(row.ids[i]);
  }
  return s;
}

void WriteCodesCsv(const std::string& path, const std::vector<CodeRow>& rows) {
  auto out = OpenOut(path);
  out << "frame,ids\n";
  for (const CodeRow& r : rows) out << FormatCodeRow(r) << "\n";
}

std::vector<CodeRow> ReadCodesCsv(const std::string& path) {
  std::vector<CodeRow> rows;
  ReadCsv(path, {"frame,ids"}, [&](const std::vector<std::string>& f, int line, std::size_t) {
    CodeRow r;
    r.frame = static_cast<std::uint64_t>(ToInt(f[0], path, line));
    std::istringstream is(f[1]);
    std::string tok;
    while (is >> tok) r.ids.push_back(static_cast<std::uint32_t>(ToInt(tok, path, line)));
    rows.push_back(std::move(r));
  });
  return rows;
}

CsvStream::CsvStream(const std::string& path, const std::string& header)
    : path_(path), out_(path, std::ios::trunc) {
  if (!out_) throw OutputError(path + ": cannot write");
  out_ << header << "\n";
}

CsvStream::CsvStream(const std::string& path, std::uint64_t keep_bytes) : path_(path) {
  // Cut through a temporary and a rename, so that a kill at any moment leaves either the old
  // file or the cut one, never an empty one.
  std::string kept;
  {
    std::ifstream in(path, std::ios::binary);
    kept.assign(std::istreambuf_iterator<char>(in), {});
  }
  if (kept.size() < keep_bytes) {
    throw OutputError(path + " holds " + std::to_string(kept.size()) + " bytes, its checkpoint " +
                      std::to_string(keep_bytes));
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream cut(tmp, std::ios::binary | std::ios::trunc);
    cut.write(kept.data(), static_cast<std::streamsize>(keep_bytes));
    if (!cut.flush()) throw OutputError(tmp + ": cannot write");
  }
  std::filesystem::rename(tmp, path);
  out_.open(path, std::ios::app);
  if (!out_) throw OutputError(path + ": cannot write");
}

void CsvStream::WriteLine(const std::string& line) {
  out_ << line << "\n";
  if (!out_) throw OutputError(path_ + ": write failed");
}

}  // namespace cogmap::expmap
