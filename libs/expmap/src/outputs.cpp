#include "cogmap/expmap/outputs.h"

#include <cogmap/core/planar.h>

#include <cstdio>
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

// Reads a CSV with the exact header; calls `row(fields, lineno)` for each data line.
template <typename F>
void ReadCsv(const std::string& path, const std::string& header, std::size_t fields, F row) {
  std::ifstream in(path);
  if (!in) throw OutputError(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw OutputError(path + ": empty file, expected header " + header);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != header)
    throw OutputError(path + ":1: expected header '" + header + "', got '" + line + "'");
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line == "\r") continue;
    const auto f = SplitCsv(line);
    if (f.size() != fields) {
      Bad(path, lineno,
          "expected " + std::to_string(fields) + " fields, got " + std::to_string(f.size()));
    }
    row(f, lineno);
  }
}

std::ofstream OpenOut(const std::string& path) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw OutputError(path + ": cannot write");
  return out;
}

}  // namespace

std::vector<Eigen::Isometry3d> MapPosesCamera(const ExperienceMap& map) {
  std::vector<Eigen::Isometry3d> out;
  for (const Pose2& p : map.FramePoses()) out.push_back(CameraFromPlanar(p));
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

void WriteLoopsCsv(const std::string& path, const std::vector<LoopEvent>& loops) {
  auto out = OpenOut(path);
  out << "frame,matched_frame,vertex,matched_vertex\n";
  for (const LoopEvent& e : loops) {
    out << e.frame << "," << e.matched_frame << "," << e.vertex << "," << e.matched_vertex << "\n";
  }
}

std::vector<LoopEvent> ReadLoopsCsv(const std::string& path) {
  std::vector<LoopEvent> loops;
  ReadCsv(path, "frame,matched_frame,vertex,matched_vertex", 4,
          [&](const std::vector<std::string>& f, int line) {
            LoopEvent e;
            e.frame = static_cast<std::uint64_t>(ToInt(f[0], path, line));
            e.matched_frame = static_cast<std::uint64_t>(ToInt(f[1], path, line));
            e.vertex = static_cast<std::uint32_t>(ToInt(f[2], path, line));
            e.matched_vertex = static_cast<std::uint32_t>(ToInt(f[3], path, line));
            loops.push_back(e);
          });
  return loops;
}

TraceRow MakeTraceRow(const FrameResult& result, const HdState& hd, const ViewActivation& view,
                      const PlaceCode& code, const std::vector<GridState>& grids) {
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
  return row;
}

std::string FormatTraceRow(const TraceRow& r) {
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%llu,%.9g,%.9g,%u,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%lld",
                static_cast<unsigned long long>(r.frame), r.hd_heading, r.hd_omega, r.view_id,
                r.view_novel ? 1 : 0, r.grid_px[0], r.grid_py[0], r.grid_px[1], r.grid_py[1],
                r.grid_px[2], r.grid_py[2], r.dg_active, static_cast<long long>(r.vertex));
  return buf;
}

void WriteTraceCsv(const std::string& path, const std::vector<TraceRow>& rows) {
  auto out = OpenOut(path);
  out << kTraceHeader << "\n";
  for (const TraceRow& r : rows) out << FormatTraceRow(r) << "\n";
}

std::vector<TraceRow> ReadTraceCsv(const std::string& path) {
  std::vector<TraceRow> rows;
  ReadCsv(path, kTraceHeader, 13, [&](const std::vector<std::string>& f, int line) {
    TraceRow r;
    r.frame = static_cast<std::uint64_t>(ToInt(f[0], path, line));
    r.hd_heading = ToDouble(f[1], path, line);
    r.hd_omega = ToDouble(f[2], path, line);
    r.view_id = static_cast<std::uint32_t>(ToInt(f[3], path, line));
    r.view_novel = ToInt(f[4], path, line) != 0;
    for (std::size_t m = 0; m < 3; ++m) {
      r.grid_px[m] = ToDouble(f[5 + 2 * m], path, line);
      r.grid_py[m] = ToDouble(f[6 + 2 * m], path, line);
    }
    r.dg_active = static_cast<int>(ToInt(f[11], path, line));
    r.vertex = ToInt(f[12], path, line);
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
  ReadCsv(path, "frame,ids", 2, [&](const std::vector<std::string>& f, int line) {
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

void CsvStream::WriteLine(const std::string& line) {
  out_ << line << "\n";
  if (!out_) throw OutputError(path_ + ": write failed");
}

}  // namespace cogmap::expmap
