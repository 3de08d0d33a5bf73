#include "cogmap/vo/vo.h"

#include <cogmap/vo/rig_offset.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

namespace cogmap::vo {
namespace {
// The config spellings of the enum options.
const config::EnumNames<Subpixel> kSubpixelNames = {{"parabola", Subpixel::kParabola},
                                                    {"affine", Subpixel::kAffine}};
const config::EnumNames<WindowSolver> kWindowSolverNames = {{"native", WindowSolver::kNative},
                                                            {"ceres", WindowSolver::kCeres}};
const config::EnumNames<LinearSolver> kLinearSolverNames = {
    {"dense_schur", LinearSolver::kDenseSchur},
    {"sparse_schur", LinearSolver::kSparseSchur},
    {"sparse_normal_cholesky", LinearSolver::kSparseNormalCholesky}};
}  // namespace

void ReadOptions(config::Reader& r, VoOptions* o) {
  r.Get("pyramid_levels", &o->pyramid_levels, 1, 6);
  r.Get("init_forward_guesses", &o->init_forward_guesses);
  r.Get("motion_prior_margin", &o->motion_prior_margin, 0.0, 10.0);
  if (o->init_forward_guesses.empty()) r.Fail("init_forward_guesses", "needs at least one entry");
  {
    config::Reader s = r.Child("selection");
    s.Get("target_points", &o->selection.target_points, 50, 20000);
    s.Get("block_size", &o->selection.block_size, 8, 256);
    s.Get("grad_offset", &o->selection.grad_offset, 0.0f, 100.0f);
    s.Get("border", &o->selection.border, 4, 64);
  }
  {
    config::Reader s = r.Child("stereo");
    s.Get("patch_radius", &o->stereo.patch_radius, 1, 5);
    s.Get("min_disparity", &o->stereo.min_disparity, 0.1f, 50.0f);
    s.Get("max_disparity", &o->stereo.max_disparity, 8.0f, 512.0f);
    s.Get("uniqueness", &o->stereo.uniqueness, 0.1f, 1.0f);
    s.Get("max_rms_error", &o->stereo.max_rms_error, 1.0f, 255.0f);
    s.GetEnum("subpixel", &o->stereo.subpixel, kSubpixelNames);
    s.Get("subpixel_iterations", &o->stereo.subpixel_iterations, 1, 20);
    s.Get("disparity_offset", &o->stereo.disparity_offset, -5.0f, 5.0f);
    s.Get("vertical_offset", &o->stereo.vertical_offset, -3.0f, 3.0f);
    s.Get("estimate_vertical_offset", &o->stereo.estimate_vertical_offset);
    s.Get("vertical_offset_keyframes", &o->stereo.vertical_offset_keyframes, 1, 100);
    s.Get("vertical_offset_deadband", &o->stereo.vertical_offset_deadband, 0.0f, 1.0f);
    s.Get("vertical_offset_smoothing", &o->stereo.vertical_offset_smoothing, 0.0, 5.0);
    s.Get("far_points", &o->stereo.far_points);
    s.Get("far_disparity", &o->stereo.far_disparity, 0.0f, 50.0f);
    if (o->stereo.far_disparity >= o->stereo.min_disparity)
      s.Fail("far_disparity", "must be below min_disparity");
  }
  {
    config::Reader s = r.Child("tracker");
    s.Get("huber", &o->tracker.huber, 0.5f, 100.0f);
    s.Get("gradient_c", &o->tracker.gradient_c, 1.0f, 1000.0f);
    s.Get("outlier_cutoff", &o->tracker.outlier_cutoff, 1.0f, 255.0f);
    s.Get("min_step", &o->tracker.min_step, 0.0f, 1.0f);
    s.Get("coarse_min_improvement", &o->tracker.coarse_min_improvement, 0.0f, 1.0f);
    s.Get("max_points_per_level", &o->tracker.max_points_per_level, 50, 100000);
    s.Get("iterations", &o->tracker.iterations);
    if (o->tracker.iterations.empty()) s.Fail("iterations", "needs at least one entry");
    for (int it : o->tracker.iterations) {
      if (it < 0 || it > 100) s.Fail("iterations", "entries must be in [0, 100]");
    }
  }
  o->tracker.levels = o->pyramid_levels;
  {
    config::Reader s = r.Child("keyframe");
    s.Get("max_flow_t_px", &o->keyframe.max_flow_t_px, 0.5, 500.0);
    s.Get("max_flow_px", &o->keyframe.max_flow_px, 0.5, 500.0);
    s.Get("flow_reference_width", &o->keyframe.flow_reference_width, 0, 8192);
    s.Get("max_brightness", &o->keyframe.max_brightness, 0.01, 5.0);
    s.Get("min_visible", &o->keyframe.min_visible, 0.0, 1.0);
    s.Get("min_points", &o->keyframe.min_points, 10, 100000);
  }
  {
    config::Reader s = r.Child("health");
    s.Get("min_inlier_fraction", &o->health.min_inlier_fraction, 0.0, 1.0);
    s.Get("max_rms", &o->health.max_rms, 1.0, 255.0);
    s.Get("degraded_rms", &o->health.degraded_rms, 1.0, 255.0);
    s.Get("min_residuals", &o->health.min_residuals, 8, 1000000);
    s.Get("max_speed", &o->health.max_speed, 0.1, 1000.0);
    s.Get("max_rotation_rate", &o->health.max_rotation_rate, 0.01, 100.0);
  }
  {
    config::Reader s = r.Child("input");
    s.Get("min_mean", &o->input.min_mean, 0.0, 255.0);
    s.Get("max_mean", &o->input.max_mean, 0.0, 255.0);
    s.Get("min_stddev", &o->input.min_stddev, 0.0, 128.0);
    s.Get("exposure_jump", &o->input.exposure_jump, 0.01, 10.0);
    if (o->input.min_mean >= o->input.max_mean) s.Fail("min_mean", "must be below max_mean");
  }
  {
    config::Reader s = r.Child("window");
    s.Get("enabled", &o->window.enabled);
    s.Get("size", &o->window.size, 2, 20);
    s.Get("fixed", &o->window.fixed, 1, 19);
    s.Get("points_per_keyframe", &o->window.points_per_keyframe, 10, 100000);
    s.Get("iterations", &o->window.iterations, 1, 100);
    s.Get("stereo_weight", &o->window.stereo_weight, 0.0, 100.0);
    s.Get("huber", &o->window.huber, 0.5, 100.0);
    s.Get("gradient_c", &o->window.gradient_c, 1.0, 1000.0);
    s.Get("max_idepth_change", &o->window.max_idepth_change, 0.01, 10.0);
    s.GetEnum("solver", &o->window.solver, kWindowSolverNames);
    s.GetEnum("linear_solver", &o->window.linear_solver, kLinearSolverNames);
    s.Get("estimate_disparity_offset", &o->window.estimate_disparity_offset);
    s.Get("defer", &o->window.defer);
    if (o->window.fixed >= o->window.size) s.Fail("fixed", "must be below window.size");
  }
}

void VelocityFromMotion(const Eigen::Isometry3d& T_prev_cur, double dt, double* v, double* omega) {
  *v = 0;
  *omega = 0;
  if (!(dt > 0)) return;
  const Eigen::Matrix3d& R = T_prev_cur.linear();
  const Eigen::Vector3d& t = T_prev_cur.translation();
  // Yaw about the camera's -y (up) axis; R(2,0) = -sin(yaw about +y).
  *omega = std::atan2(R(2, 0), std::hypot(R(2, 1), R(2, 2))) / dt;
  const double planar = std::hypot(t.x(), t.z());
  *v = (t.z() >= 0 ? planar : -planar) / dt;
}

io::Poses IntegrateOdometry(const std::vector<Odometry>& odometry) {
  io::Poses poses;
  poses.reserve(odometry.size());
  Eigen::Isometry3d T_w_c = Eigen::Isometry3d::Identity();
  for (const Odometry& odo : odometry) {
    T_w_c = Integrate(T_w_c, odo);
    poses.push_back(T_w_c);
  }
  return poses;
}

DepthDiagnostics DiagnoseDepths(const Keyframe& kf, double fx, double baseline) {
  DepthDiagnostics d;
  std::vector<double> depth, ratio;
  double frac_sum = 0;
  for (const KeyframePoint& p : kf.points) {
    d.far += p.idepth > 0 && !(p.idepth_stereo > 0);
    if (!(p.idepth > 0) || !(p.idepth_stereo > 0)) continue;
    depth.push_back(1.0 / p.idepth);
    if (p.idepth != p.idepth_stereo) ratio.push_back(p.idepth / p.idepth_stereo);
    const double disparity = p.idepth_stereo * fx * baseline;
    frac_sum += std::abs(disparity - std::round(disparity));
  }
  d.points = static_cast<int>(depth.size());
  d.refined = static_cast<int>(ratio.size());
  if (depth.empty()) return d;
  std::sort(depth.begin(), depth.end());
  const double q[5] = {0.1, 0.25, 0.5, 0.75, 0.9};
  for (int k = 0; k < 5; ++k)
    d.depth_q[k] = depth[static_cast<std::size_t>(q[k] * (depth.size() - 1))];
  d.far_fraction =
      static_cast<double>(depth.end() - std::upper_bound(depth.begin(), depth.end(), 40.0)) /
      depth.size();
  d.disparity_frac = frac_sum / depth.size();
  if (!ratio.empty()) {
    std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2, ratio.end());
    d.refine_ratio = ratio[ratio.size() / 2];
  }
  return d;
}

StereoVo::StereoVo(const VoOptions& options, const io::StereoCalib& calib)
    : options_(options),
      calib_(calib),
      camera_(CameraFromCalib(calib)),
      tracker_(options.tracker),
      optimizer_(options.window, calib.baseline, options.stereo.disparity_offset),
      vertical_offset_(options.stereo.vertical_offset) {
  options_.tracker.levels = options_.pyramid_levels;
  tracker_ = FrameTracker(options_.tracker);
}

StereoVo::InputCheck StereoVo::CheckInput(const io::StereoPair& pair) const {
  const cv::Mat& l = pair.left;
  const cv::Mat& r = pair.right;
  if (l.empty() || r.empty() || l.type() != CV_8UC1 || r.type() != CV_8UC1) return InputCheck::kBad;
  if (l.size() != r.size()) return InputCheck::kBad;
  if (width_ > 0 && (l.cols != width_ || l.rows != height_)) return InputCheck::kBad;
  const int min_side = 16 << std::max(0, options_.pyramid_levels - 1);
  if (l.cols < min_side || l.rows < min_side) return InputCheck::kBad;
  if (has_frame_ && pair.t_ns <= last_t_ns_) return InputCheck::kBad;
  for (const cv::Mat* img : {&l, &r}) {
    cv::Scalar mean, stddev;
    cv::meanStdDev(*img, mean, stddev);
    if (mean[0] < options_.input.min_mean || mean[0] > options_.input.max_mean)
      return InputCheck::kBad;
    if (stddev[0] < options_.input.min_stddev) return InputCheck::kBad;
  }
  // A repeated frame (a stalled camera driver) would read as "standing still".
  if (!last_left_.empty() && last_left_.size() == l.size() &&
      cv::norm(l, last_left_, cv::NORM_L1) == 0) {
    return InputCheck::kBad;
  }
  return InputCheck::kOk;
}

std::shared_ptr<Keyframe> StereoVo::MakeKeyframe(const io::StereoPair& pair, Pyramid left,
                                                 const Eigen::Isometry3d& T_w_c, double a,
                                                 double b) const {
  auto kf = std::make_shared<Keyframe>();
  kf->frame_seq = pair.frame_seq;
  kf->t_ns = pair.t_ns;
  kf->T_w_c = T_w_c;
  kf->a = a;
  kf->b = b;
  kf->left = std::move(left);
  // A real rig is rectified to a fraction of a pixel only; matching along the wrong row biases
  // the disparity of every oblique edge (0.3 px: synthetic highway t_err 0.25 -> 0.71 %).
  const float dv = vertical_offset_;
  const cv::Mat right = dv != 0.0f ? ShiftRows(pair.right, dv) : pair.right;
  kf->right = std::move(BuildPyramid(right, camera_, 1)[0]);
  // The rig's disparity offset as the window uses it (configured, or estimated).
  StereoOptions stereo = options_.stereo;
  stereo.disparity_offset = static_cast<float>(optimizer_.disparity_offset());
  const std::vector<Eigen::Vector2i> candidates = SelectPoints(kf->left[0], options_.selection);
  kf->candidates = static_cast<int>(candidates.size());
  for (const Eigen::Vector2i& px : candidates) {
    const float d = MatchDisparity(pair.left, right, px.x(), px.y(), stereo);
    if (d < 0) continue;
    KeyframePoint p;
    p.u = static_cast<float>(px.x());
    p.v = static_cast<float>(px.y());
    // A far point (d == 0) has no stereo depth: idepth_stereo stays 0.
    p.idepth_stereo = static_cast<float>(IdepthFromDisparity(d, calib_.fx, calib_.baseline));
    p.idepth = d > 0 ? p.idepth_stereo
                     : static_cast<float>(IdepthFromDisparity(options_.stereo.far_disparity,
                                                              calib_.fx, calib_.baseline));
    if (!(p.idepth > 0)) continue;
    kf->points.push_back(p);
  }
  return kf;
}

bool StereoVo::TrackingHealthy(const TrackResult& r, const Eigen::Isometry3d& T_last_cur,
                               double dt) const {
  if (!r.T_cur_ref.matrix().allFinite() || !std::isfinite(r.a) || !std::isfinite(r.b)) return false;
  if (r.residuals < options_.health.min_residuals) return false;
  if (r.inlier_fraction < options_.health.min_inlier_fraction) return false;
  if (r.rms > options_.health.max_rms) return false;
  if (dt > 0) {
    if (T_last_cur.translation().norm() / dt > options_.health.max_speed) return false;
    const double angle = Eigen::AngleAxisd(T_last_cur.linear()).angle();
    if (angle / dt > options_.health.max_rotation_rate) return false;
  }
  return true;
}

bool ReplacesBestAlignment(double score, double best_score, bool fallback, double margin) {
  // A sharp turn at low resolution can leave both alignments degraded and about as good; the
  // prior's is then the likelier one.
  return score > best_score * (1.0 + (fallback ? margin : 0.0));
}

TrackResult StereoVo::TrackFrame(const Pyramid& left) {
  const Keyframe& ref = *window_.back();
  const Eigen::Isometry3d T_ref_last = ref.T_w_c.inverse() * T_w_last_;
  // With a motion prior: constant velocity, then "no motion" (DSO's first fallback). Without
  // one (after (re)initialisation) the car may already move fast, beyond the pyramid's basin:
  // try a fan of forward speeds and keep the best alignment.
  std::vector<Eigen::Isometry3d> motions;
  if (has_motion_prior_) {
    motions = {T_last_motion_, Eigen::Isometry3d::Identity()};
  } else {
    for (double z : options_.init_forward_guesses) {
      Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
      M.translation() = Eigen::Vector3d(0, 0, z);
      motions.push_back(M);
    }
  }
  TrackResult best;
  double best_score = -1;
  last_guess_ = -1;
  for (std::size_t g = 0; g < motions.size(); ++g) {
    const Eigen::Isometry3d& motion = motions[g];
    TrackResult r = tracker_.Track(left, (T_ref_last * motion).inverse(), last_a_, last_b_);
    const double score = r.inlier_fraction / std::max(1.0, r.rms);
    if (ReplacesBestAlignment(score, best_score, has_motion_prior_ && g > 0,
                              options_.motion_prior_margin)) {
      best = r;
      best_score = score;
      last_guess_ = static_cast<int>(g);
    }
    if (has_motion_prior_ && TrackingHealthy(r, motion, 0.0) &&
        r.rms < options_.health.degraded_rms)
      break;
  }
  return best;
}

TrackResult StereoVo::ProbeAlignment(const io::StereoPair& pair,
                                     const Eigen::Isometry3d& T_last_cur_guess) const {
  if (window_.empty() || CheckInput(pair) == InputCheck::kBad) return {};
  const Pyramid left = BuildPyramid(pair.left, camera_, options_.pyramid_levels);
  if (window_pending_) {
    // Step would optimise the window first: do that on copies, the state stays untouched.
    std::deque<std::shared_ptr<Keyframe>> window;
    for (const auto& kf : window_) window.push_back(std::make_shared<Keyframe>(*kf));
    WindowOptimizer optimizer = optimizer_;
    optimizer.Optimize(&window);
    FrameTracker tracker(options_.tracker);
    tracker.SetReference(*window.back());
    const Eigen::Isometry3d T_ref_cur =
        window.back()->T_w_c.inverse() * T_w_last_ * T_last_cur_guess;
    return tracker.Track(left, T_ref_cur.inverse(), last_a_, last_b_);
  }
  const Eigen::Isometry3d T_ref_cur =
      window_.back()->T_w_c.inverse() * T_w_last_ * T_last_cur_guess;
  return tracker_.Track(left, T_ref_cur.inverse(), last_a_, last_b_);
}

std::shared_ptr<Keyframe> StereoVo::CalibrateVerticalOffset(const io::StereoPair& pair,
                                                            std::shared_ptr<Keyframe> kf) {
  const StereoOptions& o = options_.stereo;
  if (!o.estimate_vertical_offset ||
      static_cast<int>(vertical_offset_samples_.size()) >= o.vertical_offset_keyframes)
    return kf;
  // The photometric disparities of the keyframe's matches (without the rig's disparity offset),
  // searched again on the unshifted right image from the current offset.
  const double to_disparity = calib_.fx * calib_.baseline;
  const double disparity_offset = optimizer_.disparity_offset();
  std::vector<StereoMatch> matches;
  matches.reserve(kf->points.size());
  for (const KeyframePoint& p : kf->points) {
    if (!(p.idepth_stereo > 0)) continue;  // far points have no disparity to re-measure
    matches.push_back(
        {p.u, p.v, static_cast<float>(p.idepth_stereo * to_disparity - disparity_offset)});
  }
  RowOffsetOptions row_options;
  row_options.smoothing = o.vertical_offset_smoothing;
  const RowOffsetEstimate est =
      EstimateRowOffset(pair.left, pair.right, matches, vertical_offset_, row_options);
  if (est.matches < options_.keyframe.min_points) return kf;
  vertical_offset_samples_.push_back(est.offset);
  std::vector<double> sorted = vertical_offset_samples_;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t n = sorted.size();
  const double median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  const float applied = std::abs(median - o.vertical_offset) < o.vertical_offset_deadband
                            ? o.vertical_offset
                            : static_cast<float>(median);
  if (applied == vertical_offset_) return kf;
  vertical_offset_ = applied;
  return MakeKeyframe(pair, std::move(kf->left), kf->T_w_c, kf->a, kf->b);
}

void StereoVo::AddKeyframe(std::shared_ptr<Keyframe> kf) {
  window_.push_back(std::move(kf));
  ++keyframes_created_;
  while (static_cast<int>(window_.size()) > options_.window.size) window_.pop_front();
  if (options_.window.defer && options_.window.enabled && window_.size() > 1) {
    // Track the next frame against the new keyframe only after its optimisation.
    window_pending_ = true;
    last_window_stats_ = WindowStats();
    return;
  }
  OptimizeWindow();
}

void StereoVo::OptimizeWindow() {
  window_pending_ = false;
  last_window_stats_ = optimizer_.Optimize(&window_);
  tracker_.SetReference(*window_.back());
}

void StereoVo::Reinitialise(const io::StereoPair& pair, Pyramid left, Odometry* odo) {
  window_.clear();
  window_pending_ = false;
  auto kf = CalibrateVerticalOffset(pair, MakeKeyframe(pair, std::move(left), T_w_last_, 0.0, 0.0));
  if (static_cast<int>(kf->points.size()) >= options_.keyframe.min_points)
    AddKeyframe(std::move(kf));
  last_a_ = last_b_ = 0;
  has_motion_prior_ = false;
  odo->T_prev_cur = Eigen::Isometry3d::Identity();
  odo->v = odo->omega = 0;
  odo->quality = 0;
}

Odometry StereoVo::Step(const io::StereoPair& pair) {
  Odometry odo;
  odo.frame_seq = pair.frame_seq;
  odo.t_ns = pair.t_ns;
  if (CheckInput(pair) == InputCheck::kBad) {
    odo.status = OdometryStatus::kBadInput;
    odo.quality = 0;
    return odo;
  }
  const double dt = has_frame_ ? 1e-9 * static_cast<double>(pair.t_ns - last_t_ns_) : 0.0;
  odo.dt = dt;
  Pyramid left = BuildPyramid(pair.left, camera_, options_.pyramid_levels);
  const double mean = cv::mean(pair.left)[0];
  if (window_.empty()) {
    odo.status = OdometryStatus::kInitialising;
    Reinitialise(pair, std::move(left), &odo);
  } else {
    // A sudden exposure change shifts the affine guess before alignment starts.
    const double exposure_step = last_mean_ > 0 ? std::log(mean / last_mean_) : 0.0;
    const bool exposure_jump = std::abs(exposure_step) > options_.input.exposure_jump;
    if (exposure_jump) last_a_ += exposure_step;
    if (window_pending_) OptimizeWindow();
    const TrackResult r = TrackFrame(left);
    const Keyframe& ref = *window_.back();
    last_reference_ = window_.back();
    last_was_keyframe_ = false;
    Eigen::Isometry3d T_w_cur = ref.T_w_c * r.T_cur_ref.inverse();
    if (!TrackingHealthy(r, T_w_last_.inverse() * T_w_cur, dt)) {
      odo.status = OdometryStatus::kLost;
      Reinitialise(pair, std::move(left), &odo);
    } else {
      odo.status = (r.rms > options_.health.degraded_rms || exposure_jump)
                       ? OdometryStatus::kDegraded
                       : OdometryStatus::kOk;
      odo.quality = std::clamp(
          r.inlier_fraction * std::min(1.0, options_.health.degraded_rms / r.rms), 0.0, 1.0);
      const KeyframeOptions& k = options_.keyframe;
      const double flow_scale = k.flow_reference_width > 0
                                    ? static_cast<double>(pair.left.cols) / k.flow_reference_width
                                    : 1.0;
      const bool new_kf =
          r.flow_t_rms > flow_scale * k.max_flow_t_px || r.flow_rms > flow_scale * k.max_flow_px ||
          std::abs(r.a) > k.max_brightness || r.visible_fraction < k.min_visible || exposure_jump;
      last_a_ = r.a;
      last_b_ = r.b;
      if (new_kf) {
        const double a_abs = ref.a + r.a;
        const double b_abs = r.b + std::exp(r.a) * ref.b;
        auto kf = CalibrateVerticalOffset(
            pair, MakeKeyframe(pair, std::move(left), T_w_cur, a_abs, b_abs));
        if (static_cast<int>(kf->points.size()) >= k.min_points) {
          AddKeyframe(std::move(kf));
          T_w_cur = window_.back()->T_w_c;
          last_was_keyframe_ = true;
          last_a_ = last_b_ = 0;
        }
      }
      odo.T_prev_cur = T_w_last_.inverse() * T_w_cur;
      VelocityFromMotion(odo.T_prev_cur, dt, &odo.v, &odo.omega);
      T_last_motion_ = odo.T_prev_cur;
      has_motion_prior_ = true;
      T_w_last_ = T_w_cur;
      last_track_ = r;
    }
  }
  if (!has_frame_) {
    width_ = pair.left.cols;
    height_ = pair.left.rows;
  }
  has_frame_ = true;
  last_t_ns_ = pair.t_ns;
  last_mean_ = mean;
  last_left_ = pair.left.clone();
  return odo;
}

}  // namespace cogmap::vo
