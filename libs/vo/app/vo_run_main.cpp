// cogmap-vo-run: runs StereoVo over a KITTI-layout dataset, writes the integrated poses (KITTI
// format), prints ms per frame and, with ground truth, the devkit errors and the end-point drift.
#include <cogmap/config/reader.h>
#include <cogmap/config/shipped.h>
#include <cogmap/core/heap.h>
#include <cogmap/eval/metrics.h>
#include <cogmap/io/kitti.h>
#include <cogmap/vo/vo.h>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

void PlotTrajectories(const std::string& path, const cogmap::io::Poses& gt,
                      const cogmap::io::Poses& est, const std::string& title) {
  double min_x = 1e9, max_x = -1e9, min_z = 1e9, max_z = -1e9;
  for (const auto* poses : {&gt, &est}) {
    for (const auto& T : *poses) {
      min_x = std::min(min_x, T.translation().x());
      max_x = std::max(max_x, T.translation().x());
      min_z = std::min(min_z, T.translation().z());
      max_z = std::max(max_z, T.translation().z());
    }
  }
  const int size = 900, margin = 50;
  const double span = std::max({max_x - min_x, max_z - min_z, 1.0});
  const double s = (size - 2 * margin) / span;
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  // Centre the shorter axis.
  const double off_x = 0.5 * (span - (max_x - min_x)), off_z = 0.5 * (span - (max_z - min_z));
  auto to_px = [&](const Eigen::Isometry3d& T) {
    return cv::Point(static_cast<int>(margin + (T.translation().x() - min_x + off_x) * s),
                     static_cast<int>(size - margin - (T.translation().z() - min_z + off_z) * s));
  };
  for (std::size_t i = 1; i < gt.size(); ++i)
    cv::line(img, to_px(gt[i - 1]), to_px(gt[i]), {0, 0, 0}, 5);
  for (std::size_t i = 1; i < est.size(); ++i)
    cv::line(img, to_px(est[i - 1]), to_px(est[i]), {0, 0, 255}, 1);
  cv::putText(img, title, {10, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1);
  cv::putText(img,
              "black: ground truth, red: VO  (x right, z forward; " +
                  std::to_string(static_cast<int>(span)) + " m span)",
              {10, size - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1);
  cv::imwrite(path, img);
}

// One CSV row per frame: the depth sources and quantiles of the points the frame was tracked
// with, and the per-frame scale |t_vo| / |t_gt| (empty without ground truth).
void WriteDiagRow(std::FILE* f, std::size_t i, const cogmap::vo::StereoVo& vo,
                  const cogmap::Odometry& o, const cogmap::io::KittiDataset& data) {
  cogmap::vo::DepthDiagnostics d;
  if (vo.last_reference())
    d = cogmap::vo::DiagnoseDepths(*vo.last_reference(), data.calib().fx, data.calib().baseline);
  const cogmap::vo::TrackResult& r = vo.last_track();
  const double t_vo = o.T_prev_cur.translation().norm();
  double t_gt = -1;
  if (data.has_poses() && i > 0 && i < data.poses().size())
    t_gt = (data.poses()[i - 1].inverse() * data.poses()[i]).translation().norm();
  const double window_share = d.points > 0 ? static_cast<double>(d.refined) / d.points : 0.0;
  std::fprintf(f, "%zu,%d,%d,%.5f,", i, static_cast<int>(o.status), vo.last_was_keyframe() ? 1 : 0,
               t_vo);
  if (t_gt > 0) {
    std::fprintf(f, "%.5f,%.5f,", t_gt, t_vo / t_gt);
  } else {
    std::fprintf(f, ",,");
  }
  const int candidates = vo.last_reference() ? vo.last_reference()->candidates : 0;
  std::fprintf(
      f, "%d,%.4f,%.4f,%.2f,%.2f,%.2f,%.2f,%.2f,%.4f,%.5f,%.4f,%.3f,%.3f,%.5f,%.3f,%.4f,%d,%d\n",
      d.points, 1.0 - window_share, window_share, d.depth_q[0], d.depth_q[1], d.depth_q[2],
      d.depth_q[3], d.depth_q[4], d.far_fraction, d.refine_ratio, d.disparity_frac, r.rms,
      r.inlier_fraction, vo.right_a(), vo.right_b(), vo.disparity_offset(), candidates, d.far);
}

// Path length ratio VO / GT over consecutive stretches of 10 frames and overall: a scale error
// shows as a ratio away from 1, a scale drift as a trend.
void PrintScaleTrend(const cogmap::io::Poses& gt, const cogmap::io::Poses& est) {
  const std::size_t n = std::min(gt.size(), est.size());
  const std::size_t step = n > 200 ? n / 10 : 10;
  std::printf("path length ratio VO/GT per %zu frames:", step);
  double all_vo = 0, all_gt = 0;
  for (std::size_t a = 0; a + 1 < n; a += step) {
    double l_vo = 0, l_gt = 0;
    for (std::size_t i = a + 1; i <= std::min(n - 1, a + step); ++i) {
      l_vo += (est[i].translation() - est[i - 1].translation()).norm();
      l_gt += (gt[i].translation() - gt[i - 1].translation()).norm();
    }
    all_vo += l_vo;
    all_gt += l_gt;
    if (l_gt > 1e-6) std::printf(" %.4f", l_vo / l_gt);
  }
  std::printf("\npath length ratio VO/GT overall %.5f\n", all_gt > 0 ? all_vo / all_gt : 0.0);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Direct sparse stereo VO over a KITTI-layout dataset"};
  std::string dataset_dir, out_path, config_path, plot_path;
  std::size_t frames = 0;
  app.add_option("--dataset", dataset_dir, "KITTI-layout folder")->required();
  app.add_option("--out", out_path, "output poses (KITTI format)")->required();
  app.add_option("--frames", frames, "number of frames (0 = all)");
  app.add_option("--config", config_path,
                 "VO options YAML such as config/vo.yaml (default: the vo section of the shipped "
                 "config/default.yaml, as cogmap run uses)");
  app.add_option("--plot", plot_path, "trajectory plot PNG (needs poses.txt)");
  bool verbose = false;
  app.add_flag("--verbose", verbose, "per-frame tracking diagnostics on stderr");
  bool probe_gt = false;
  app.add_flag("--probe-gt", probe_gt,
               "with --verbose: also align every frame from the ground-truth motion and print "
               "both alignments (wrong basin vs ambiguous image)");
  std::string diag_path;
  app.add_option("--diag", diag_path,
                 "per-frame CSV: depth sources and quantiles of the tracked points, per-frame "
                 "scale against ground truth");
  CLI11_PARSE(app, argc, argv);
  cogmap::core::KeepLargeBlocksInHeap();
  try {
    cogmap::vo::VoOptions options;
    if (!config_path.empty()) {
      options = cogmap::config::ParseFile<cogmap::vo::VoOptions>(config_path);
    } else {
      options = cogmap::config::ParseSection<cogmap::vo::VoOptions>(
          cogmap::config::ShippedSystemConfigFor("cogmap-vo-run", "vo"), "vo");
    }
    const cogmap::io::KittiDataset data(dataset_dir);
    const std::size_t n = frames == 0 ? data.size() : std::min(frames, data.size());
    cogmap::vo::StereoVo vo(options, data.calib());
    std::vector<cogmap::Odometry> odometry;
    std::vector<double> ms, cpu_ms;    // wall and process CPU time of Step()
    std::vector<bool> keyframe_frame;  // Step() made a keyframe (or (re)initialised)
    std::map<int, int> status_count;
    std::FILE* diag = nullptr;
    if (!diag_path.empty()) {
      diag = std::fopen(diag_path.c_str(), "w");
      if (!diag) throw std::runtime_error(diag_path + ": cannot write");
      std::fprintf(diag,
                   "frame,status,keyframe,t_vo,t_gt,scale,points,stereo_share,window_share,"
                   "z10,z25,z50,z75,z90,far40_share,window_idepth_ratio,disp_subpx_frac,rms,"
                   "inliers,right_a,right_b,disparity_offset,candidates,far_points\n");
    }
    for (std::size_t i = 0; i < n; ++i) {
      const cogmap::io::StereoPair pair = data.Load(i);
      const auto t0 = std::chrono::steady_clock::now();
      const std::clock_t c0 = std::clock();
      cogmap::vo::TrackResult probe;
      const std::size_t keyframes_before = vo.num_keyframes_created();
      const bool probing = probe_gt && data.has_poses() && i > 0 && i < data.poses().size();
      if (probing) probe = vo.ProbeAlignment(pair, data.poses()[i - 1].inverse() * data.poses()[i]);
      odometry.push_back(vo.Step(pair));
      cpu_ms.push_back(1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
      ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      ++status_count[static_cast<int>(odometry.back().status)];
      keyframe_frame.push_back(vo.num_keyframes_created() > keyframes_before);
      if (verbose) {
        const auto& o = odometry.back();
        const auto& r = vo.last_track();
        const auto& w = vo.last_window_stats();
        double gt_step = 0;
        if (data.has_poses() && i > 0) {
          gt_step = (data.poses()[i - 1].inverse() * data.poses()[i]).translation().norm();
        }
        std::fprintf(
            stderr,
            "%4zu st %d q %.2f |t| %.3f (gt %.3f) v %.2f w %.4f rms %.2f inl %.2f vis %.2f "
            "flow %.1f flow_t %.1f a %.3f b %.2f res %d kf %zu ms %.1f | ba pts %d tres %d it %d "
            "%.1f ms cost %.0f->%.0f guess %d yaw_sigma %.4f deg\n",
            i, static_cast<int>(o.status), o.quality, o.T_prev_cur.translation().norm(), gt_step,
            o.v, o.omega, r.rms, r.inlier_fraction, r.visible_fraction, r.flow_rms, r.flow_t_rms,
            r.a, r.b, r.residuals, vo.num_keyframes_created(), ms.back(), w.points,
            w.temporal_residuals, w.iterations, w.solve_ms, w.initial_cost, w.final_cost,
            vo.last_guess(), r.yaw_sigma * 180.0 / M_PI);
      }
      if (diag) WriteDiagRow(diag, i, vo, odometry.back(), data);
      if (probing && verbose) {
        // The ground-truth guess's alignment beside Step's (scored as TrackFrame scores).
        const cogmap::vo::TrackResult& r = vo.last_track();
        const Eigen::Isometry3d d = probe.T_cur_ref * r.T_cur_ref.inverse();
        std::fprintf(stderr,
                     "%4zu probe gt: rms %.2f inl %.2f score %.4f | step: rms %.2f inl %.2f "
                     "score %.4f | apart %.2f deg %.3f m\n",
                     i, probe.rms, probe.inlier_fraction,
                     probe.inlier_fraction / std::max(1.0, probe.rms), r.rms, r.inlier_fraction,
                     r.inlier_fraction / std::max(1.0, r.rms),
                     Eigen::AngleAxisd(d.linear()).angle() * 180.0 / M_PI, d.translation().norm());
      }
      if ((i + 1) % 500 == 0) std::fprintf(stderr, "frame %zu / %zu\n", i + 1, n);
    }
    if (diag) std::fclose(diag);
    const cogmap::io::Poses est = cogmap::vo::IntegrateOdometry(odometry);
    cogmap::io::WriteKittiPoses(out_path, est);
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    double total = 0;
    for (double m : ms) total += m;
    std::printf("frames %zu  keyframes %zu  ms/frame mean %.2f median %.2f max %.2f\n", n,
                vo.num_keyframes_created(), total / n, sorted[n / 2], sorted.back());
    std::vector<double> cpu_sorted = cpu_ms;
    std::sort(cpu_sorted.begin(), cpu_sorted.end());
    double cpu_total = 0;
    for (double m : cpu_ms) cpu_total += m;
    std::printf("cpu ms/frame mean %.2f median %.2f p95 %.2f p99 %.2f max %.2f (one thread)\n",
                cpu_total / n, cpu_sorted[n / 2], cpu_sorted[(95 * n) / 100],
                cpu_sorted[(99 * n) / 100], cpu_sorted.back());
    // Keyframe frames carry stereo matching and the window optimisation; the others track only.
    double kf_total = 0, other_total = 0;
    std::size_t kf_frames = 0;
    for (std::size_t i = 0; i < n; ++i) {
      (keyframe_frame[i] ? kf_total : other_total) += cpu_ms[i];
      kf_frames += keyframe_frame[i];
    }
    std::printf("cpu ms/frame keyframes %.2f (%zu frames) others %.2f (%zu frames)\n",
                kf_total / std::max<std::size_t>(1, kf_frames), kf_frames,
                other_total / std::max<std::size_t>(1, n - kf_frames), n - kf_frames);
    std::printf("status ok %d initialising %d degraded %d lost %d bad_input %d\n", status_count[0],
                status_count[1], status_count[2], status_count[3], status_count[4]);
    std::printf("rig offsets (px): vertical %.3f  disparity %.3f\n", vo.vertical_offset(),
                vo.disparity_offset());
    if (data.has_poses() && data.poses().size() >= n) {
      cogmap::io::Poses gt(data.poses().begin(), data.poses().begin() + n);
      const Eigen::Isometry3d T0_inv = gt.front().inverse();
      for (auto& T : gt) T = T0_inv * T;
      const double length = cogmap::eval::PathLength(gt);
      const double drift = (est.back().translation() - gt.back().translation()).norm();
      std::printf("gt path %.2f m  end-point drift %.3f m = %.3f %%\n", length, drift,
                  100.0 * drift / std::max(length, 1e-9));
      PrintScaleTrend(gt, est);
      const cogmap::eval::KittiErrors k = cogmap::eval::KittiDevkitErrors(gt, est);
      std::printf("KITTI devkit: segments %d  t_err %.3f %%  r_err %.4f deg/100m\n", k.segments,
                  k.t_err_pct, k.r_err_deg_per_100m);
      for (const auto& l : k.per_length) {
        if (l.segments == 0) continue;
        std::printf("  L=%4.0f m  segments %5d  t_err %.3f %%  r_err %.4f deg/100m\n", l.length_m,
                    l.segments, l.t_err_pct, l.r_err_deg_per_100m);
      }
      if (!plot_path.empty()) {
        char title[200];
        if (k.segments > 0) {
          std::snprintf(title, sizeof(title),
                        "%zu frames, %.0f m: end drift %.2f %%, t_err %.2f %%, r_err %.3f deg/100m",
                        n, length, 100.0 * drift / std::max(length, 1e-9), k.t_err_pct,
                        k.r_err_deg_per_100m);
        } else {
          std::snprintf(title, sizeof(title), "%zu frames, %.0f m: end-point drift %.2f %%", n,
                        length, 100.0 * drift / std::max(length, 1e-9));
        }
        PlotTrajectories(plot_path, gt, est, title);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cogmap-vo-run: %s\n", e.what());
    return 1;
  }
  return 0;
}
