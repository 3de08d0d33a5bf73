// cogmap-evidence-bvc: the BVC region's library on recorded inputs. Reads a rendered or KITTI
// dataset (stereo pairs + ground truth poses) and the VO poses of an earlier run
// (OUT/vo_poses.txt), steps libs/bvc on every frame (heading: VO yaw) and checks every match
// against ground truth: a match is correct when the measured relative pose is within
// --max-error-m / --max-error-deg of the true one. Recall counts the stored frames that have
// a stored place of an earlier pass (older than exclude_recent_m) within --revisit-m by ground
// truth. Prints one line per match and a summary: the step's CPU time (depth + Step) per frame
// and the slowest frames, the stored places kept and their memory.
// With --out DIR, writes DIR/bvc.csv and DIR/bvc_codes.csv as the region does, so that
// `cogmap report --run DIR --gt GT` draws the precision-recall curve and the firing-rate maps.
#include <cogmap/bvc/outputs.h>
#include <cogmap/evidence/evidence.h>
#include <cogmap/io/kitti.h>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <tuple>

using namespace cogmap;

namespace {

struct Args {
  std::string dataset, vo, config = "config/bvc.yaml", out;
  std::size_t first = 0, last = 0;  // last 0: all frames
  double revisit_m = 10.0, max_error_m = 1.0, max_error_deg = 2.0;
};

// CPU time of this thread: the step's cost without the waits of a loaded machine (wall-clock
// steps of 250-630 ms were frames that registered nothing, preempted).
double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

Pose2 RelativePose(const Pose2& m, const Pose2& c) {
  const double cs = std::cos(m.yaw), sn = std::sin(m.yaw);
  return {cs * (c.x - m.x) + sn * (c.y - m.y), -sn * (c.x - m.x) + cs * (c.y - m.y),
          WrapAngle(c.yaw - m.yaw)};
}

int Run(const Args& a) {
  cv::setNumThreads(1);
  const auto options = config::ParseFile<bvc::BvcOptions>(a.config);
  const io::KittiDataset data(a.dataset);
  if (!data.has_poses()) throw std::runtime_error("dataset has no poses.txt");
  const io::Poses vo = io::ReadKittiPoses(a.vo);
  const std::size_t last = std::min({a.last ? a.last : data.size(), data.size(), vo.size()});
  bvc::BvcCells cells(options);
  std::vector<double> ms;
  std::vector<std::tuple<double, std::size_t, int>> slowest;  // CPU ms, frame, registrations
  std::vector<std::pair<std::size_t, double>> stored;         // frame, path (ground truth)
  int matches = 0, correct = 0, revisits = 0, revisits_matched = 0;
  int opposite_matches = 0, opposite_correct = 0;  // relative yaw over 90 degrees
  double path = 0.0;
  std::ofstream rows, codes;
  if (!a.out.empty()) {
    std::filesystem::create_directories(a.out);
    rows.open(a.out + "/bvc.csv");
    codes.open(a.out + "/bvc_codes.csv");
    if (!rows || !codes) throw std::runtime_error(a.out + ": cannot write bvc.csv");
    rows << bvc::kBvcHeader << "\n";
    codes << bvc::kBvcCodesHeader << "\n";
  }
  for (std::size_t k = a.first; k < last; ++k) {
    const io::StereoPair pair = data.Load(k);
    const Pose2 gt = PlanarFromCamera(data.poses()[k]);
    if (k > a.first) {
      const Pose2 prev = PlanarFromCamera(data.poses()[k - 1]);
      path += std::hypot(gt.x - prev.x, gt.y - prev.y);
    }
    const double t0 = ThreadCpuMs();
    const auto points = bvc::BoundaryPoints(pair.left, pair.right, data.calib(), options.depth);
    const auto act = cells.Step(k, 0, points, vo[k], PlanarFromCamera(vo[k]).yaw);
    ms.push_back(ThreadCpuMs() - t0);
    slowest.emplace_back(ms.back(), k, act.tried);
    // A frame without a code can still register (match.opposite_lag_m): its rows and match
    // count, the recall counts stored frames.
    if (!act.stored && act.attempts.empty()) continue;
    if (rows.is_open()) {
      for (const bvc::BvcRow& r : bvc::RowsOf(act)) rows << bvc::FormatBvcRow(r) << "\n";
      if (act.stored) codes << bvc::FormatBvcCodeRow(act) << "\n";
    }
    bool revisit = false;
    if (act.stored) {
      for (const auto& [f, p] : stored) {
        const Pose2 o = PlanarFromCamera(data.poses()[f]);
        if (p < path - options.match.exclude_recent_m &&
            std::hypot(o.x - gt.x, o.y - gt.y) < a.revisit_m) {
          revisit = true;
        }
      }
      stored.emplace_back(k, path);
      revisits += revisit;
    }
    if (!act.matched) {
      if (revisit) {
        std::printf("revisit frame %zu unmatched: %d tried, best fitness %.2f margin %.3f (%lu)\n",
                    k, act.tried, act.fitness, act.margin,
                    static_cast<unsigned long>(act.match_frame_seq));
      }
      continue;
    }
    ++matches;
    const Pose2 truth = RelativePose(PlanarFromCamera(data.poses()[act.match_frame_seq]), gt);
    const double et = std::hypot(act.pose.x - truth.x, act.pose.y - truth.y);
    const double ey = std::fabs(WrapAngle(act.pose.yaw - truth.yaw)) * 180.0 / M_PI;
    const bool ok = et <= a.max_error_m && ey <= a.max_error_deg;
    correct += ok;
    revisits_matched += ok && revisit;
    const bool opposite = std::fabs(truth.yaw) > M_PI / 2;
    opposite_matches += opposite;
    opposite_correct += opposite && ok;
    std::printf(
        "match frame %zu -> %lu: measured (%.2f, %.2f, %.2f deg) true (%.2f, %.2f, %.2f deg) "
        "error %.2f m %.2f deg fitness %.2f margin %.3f sigma along %.2f m (axis %.0f deg) "
        "across %.2f m%s %s\n",
        k, static_cast<unsigned long>(act.match_frame_seq), act.pose.x, act.pose.y,
        act.pose.yaw * 180 / M_PI, truth.x, truth.y, truth.yaw * 180 / M_PI, et, ey, act.fitness,
        act.margin, act.sigma_along_m, act.along_yaw * 180 / M_PI, act.sigma_across_m,
        opposite ? " opposite" : "", ok ? "correct" : "WRONG");
  }
  std::sort(slowest.rbegin(), slowest.rend());
  std::printf("slowest steps:");
  for (std::size_t k = 0; k < std::min<std::size_t>(5, slowest.size()); ++k) {
    const auto& [t, frame, tried] = slowest[k];
    std::printf(" frame %zu %.1f ms (%d registered);", frame, t, tried);
  }
  const std::size_t bytes = cells.PlacesMemoryBytes(), kept = cells.places().size();
  std::printf("\nstored places kept %zu of %zu codes, %.1f MB (%.1f KB a place)\n", kept,
              stored.size(), bytes / 1e6, kept ? bytes / 1e3 / kept : 0.0);
  std::vector<double> sorted = ms;
  std::sort(sorted.begin(), sorted.end());
  const auto pct = [&](double q) {
    return sorted.empty() ? 0.0 : sorted[static_cast<std::size_t>(q * (sorted.size() - 1))];
  };
  std::printf(
      "frames %zu-%zu: %zu stored, %d matches, %d correct, %d wrong (precision %.1f %%); "
      "opposite-direction matches %d, correct %d; stored frames on a revisit (GT within %.0f m "
      "of an older place) %d, matched correctly %d (recall %.1f %%); step (depth + Step, CPU "
      "ms) p50 %.2f p90 %.2f p99 %.2f max %.2f\n",
      a.first, last - 1, stored.size(), matches, correct, matches - correct,
      matches ? 100.0 * correct / matches : 100.0, opposite_matches, opposite_correct, a.revisit_m,
      revisits, revisits_matched, revisits ? 100.0 * revisits_matched / revisits : 0.0, pct(0.5),
      pct(0.9), pct(0.99), pct(1.0));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"cogmap-evidence-bvc: BVC place recognition on recorded inputs vs ground truth"};
  app.add_option("--dataset", a.dataset, "KITTI-layout dataset with poses.txt")->required();
  app.add_option("--vo", a.vo, "VO poses of an earlier run (KITTI format)")->required();
  app.add_option("--config", a.config, "bvc options file");
  app.add_option("--first", a.first, "first frame");
  app.add_option("--last", a.last, "one past the last frame (0: all)");
  app.add_option("--revisit-m", a.revisit_m, "ground-truth distance of a revisit");
  app.add_option("--max-error-m", a.max_error_m, "largest translation error of a correct match");
  app.add_option("--max-error-deg", a.max_error_deg, "largest yaw error of a correct match");
  app.add_option("--out", a.out, "folder for bvc.csv and bvc_codes.csv (cogmap report --run)");
  CLI11_PARSE(app, argc, argv);
  return evidence::ReportErrors("cogmap-evidence-bvc", [&] { return Run(a); });
}
