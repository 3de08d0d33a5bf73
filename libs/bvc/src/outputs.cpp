#include <cogmap/bvc/outputs.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace cogmap::bvc {
namespace {

[[noreturn]] void Fail(const std::string& path, int line, const std::string& why) {
  throw std::runtime_error(path + ":" + std::to_string(line) + ": " + why);
}

// Calls row(fields, line) for every line after the header, which must be `header` (or
// `older`, a header with the first `older_columns` columns only).
template <typename F>
void ReadCsv(const std::string& path, const std::string& header, std::size_t columns, F row,
             const std::string& older = "", std::size_t older_columns = 0) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string s;
  if (!std::getline(in, s) || (s != header && (older.empty() || s != older))) {
    Fail(path, 1, "expected the header '" + header + "'");
  }
  if (s != header) columns = older_columns;
  for (int line = 2; std::getline(in, s); ++line) {
    std::vector<std::string> f;
    std::stringstream ss(s);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() != columns) Fail(path, line, "expected " + std::to_string(columns) + " fields");
    try {
      row(f, line);
    } catch (const std::logic_error&) {  // std::stod and friends
      Fail(path, line, "not a number");
    }
  }
}

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

}  // namespace

std::vector<BvcRow> RowsOf(const BvcActivation& a) {
  std::vector<BvcRow> rows;
  if (!a.stored && a.attempts.empty()) return rows;  // attempts without a code: opposite_lag_m
  for (const BvcAttempt& t : a.attempts) {
    rows.push_back({a.frame_seq, static_cast<std::int64_t>(t.frame_seq), t});
  }
  if (rows.empty()) rows.push_back({a.frame_seq, -1, {}});
  return rows;
}

std::string FormatBvcRow(const BvcRow& r) {
  const BvcAttempt& t = r.attempt;
  return std::to_string(r.frame) + "," + std::to_string(r.candidate) + "," + Num(t.key_distance) +
         "," + Num(t.similarity) + "," + Num(t.fitness) + "," + Num(t.margin) + "," + Num(t.rms_m) +
         "," + Num(t.pose.x) + "," + Num(t.pose.y) + "," + Num(t.pose.yaw) + "," +
         (t.accepted ? "1" : "0") + "," + Num(t.along_yaw) + "," + Num(t.sigma_along_m) + "," +
         Num(t.sigma_across_m);
}

std::vector<BvcRow> ReadBvcCsv(const std::string& path) {
  std::vector<BvcRow> rows;
  const auto read = [&](const std::vector<std::string>& f, int) {
    BvcRow r;
    r.frame = std::stoull(f[0]);
    r.candidate = std::stoll(f[1]);
    BvcAttempt& t = r.attempt;
    t.frame_seq = r.candidate >= 0 ? static_cast<std::uint64_t>(r.candidate) : 0;
    t.key_distance = std::stod(f[2]);
    t.similarity = std::stod(f[3]);
    t.fitness = std::stod(f[4]);
    t.margin = std::stod(f[5]);
    t.rms_m = std::stod(f[6]);
    t.pose = {std::stod(f[7]), std::stod(f[8]), std::stod(f[9])};
    t.accepted = f[10] == "1";
    if (f.size() > 11) {
      t.along_yaw = std::stod(f[11]);
      t.sigma_along_m = std::stod(f[12]);
      t.sigma_across_m = std::stod(f[13]);
    }
    rows.push_back(r);
  };
  ReadCsv(path, kBvcHeader, 14, read, kBvcHeaderV1, 11);
  return rows;
}

std::string FormatBvcCodeRow(const BvcActivation& a) {
  std::string s = std::to_string(a.frame_seq) + "," + std::to_string(a.n_directions) + "," +
                  std::to_string(a.n_distances) + ",";
  for (std::size_t k = 0; k < a.code.size(); ++k) {
    if (k) s += ' ';
    char b[16];
    std::snprintf(b, sizeof b, "%.3g", a.code[k]);
    s += b;
  }
  return s;
}

std::vector<BvcCodeRow> ReadBvcCodesCsv(const std::string& path) {
  std::vector<BvcCodeRow> rows;
  ReadCsv(path, kBvcCodesHeader, 4, [&](const std::vector<std::string>& f, int line) {
    BvcCodeRow r;
    r.frame = std::stoull(f[0]);
    r.n_directions = std::stoi(f[1]);
    r.n_distances = std::stoi(f[2]);
    std::istringstream is(f[3]);
    for (float v; is >> v;) r.rates.push_back(v);
    if (r.rates.size() != static_cast<std::size_t>(r.n_directions) * r.n_distances) {
      Fail(path, line, "expected n_directions x n_distances rates");
    }
    rows.push_back(std::move(r));
  });
  return rows;
}

}  // namespace cogmap::bvc
