#pragma once
// Direct sparse stereo visual odometry after Stereo DSO (Wang et al. 2017), as the paper's
// "Direct Sparse Stereo Visual Odometry" section describes it: static stereo initialisation,
// frame-to-keyframe direct alignment, keyframe decision by optical flow and brightness change,
// and a windowed joint optimisation of keyframe poses, affine brightness and inverse depths
// with temporal and static-stereo residuals (Ceres).
//
// Per frame the caller hands a rectified stereo pair to StereoVo::Step and gets an Odometry:
// dt, the paper's v and omega, the relative SE(3) T_prev_cur, a status and a quality.
#include <cogmap/config/reader.h>
#include <cogmap/core/types.h>
#include <cogmap/io/kitti.h>
#include <cogmap/vo/stereo_points.h>
#include <cogmap/vo/tracker.h>
#include <cogmap/vo/window_optimizer.h>

#include <Eigen/Geometry>

#include <deque>
#include <memory>
#include <vector>

namespace cogmap::vo {

struct KeyframeOptions {
  double max_flow_t_px = 100.0;  ///< new keyframe when the translation-only rms flow exceeds this
  double max_flow_px = 200.0;    ///< ... or the full rms flow exceeds this
  /// px; > 0: the two flow thresholds hold for images this wide and scale with the width (a
  /// keyframe after the same turn at every resolution, as DSO's (w + h) normalisation); 0: px
  int flow_reference_width = 1241;
  double max_brightness = 0.25;  ///< ... or |relative affine a| (log exposure ratio) exceeds this
  double min_visible = 0.6;      ///< ... or fewer of the reference points stay in view
  int min_points = 150;          ///< a keyframe needs this many points with stereo depth
};

struct HealthOptions {
  double min_inlier_fraction = 0.45;  ///< below: tracking lost
  double max_rms = 22.0;              ///< grey levels; above: tracking lost
  double degraded_rms = 12.0;         ///< grey levels; above: status degraded
  int min_residuals = 400;            ///< level-0 residuals inside the image; below: lost
  double max_speed = 60.0;            ///< m/s; faster motion is taken as a tracking failure
  double max_rotation_rate = 3.0;     ///< rad/s; faster rotation is taken as a tracking failure
};

struct InputOptions {
  double min_mean = 6.0;        ///< grey; a darker left image is "black"
  double max_mean = 245.0;      ///< grey; a brighter one is "saturated"
  double min_stddev = 2.0;      ///< grey; a flatter image carries no texture
  double exposure_jump = 0.35;  ///< |change of a| between frames flagged as exposure jump
};

struct VoOptions {
  int pyramid_levels = 4;  ///< image pyramid depth (1241x376 -> 155x47)
  /// m per frame; forward motions tried when no motion prior exists (first frame after init)
  std::vector<double> init_forward_guesses = {0.0, 0.5, 1.0, 1.5, 2.0, 2.5, -0.5};
  /// With a motion prior, the "no motion" fallback replaces the constant-velocity alignment only
  /// when its score (inlier share / rms) is higher by more than this fraction (0: any higher).
  double motion_prior_margin = 0.1;
  SelectionOptions selection;
  StereoOptions stereo;
  TrackerOptions tracker;
  KeyframeOptions keyframe;
  HealthOptions health;
  InputOptions input;
  WindowOptions window;
};
void ReadOptions(config::Reader& r, VoOptions* o);

// Where the depths of the tracked points come from and how far they are (cogmap-vo-run --diag):
// the scale of a stereo VO is only as good as the inverse depths it tracks with.
struct DepthDiagnostics {
  int points = 0;             ///< points with stereo depth of the reference keyframe
  int far = 0;                ///< far points (no stereo depth, StereoOptions::far_points)
  int refined = 0;            ///< of them moved by the window (temporal + stereo residuals)
  double depth_q[5] = {};     ///< m, depth quantiles 10, 25, 50, 75, 90 %
  double far_fraction = 0;    ///< points beyond 40 m (KITTI: disparity < ~9.5 px)
  double refine_ratio = 1;    ///< median idepth / idepth_stereo of the refined points
  double disparity_frac = 0;  ///< mean |disparity - round(disparity)| of the stereo depths (0.25
                              ///< when sub-pixel values are uniform; lower = pixel locking)
};
DepthDiagnostics DiagnoseDepths(const Keyframe& kf, double fx, double baseline);

// Whether an alignment scoring `score` (inlier share / rms) replaces the best one so far: a
// fallback guess (not the motion prior's) must beat it by more than `margin` (a fraction).
bool ReplacesBestAlignment(double score, double best_score, bool fallback, double margin);

class StereoVo {
 public:
  StereoVo(const VoOptions& options, const io::StereoCalib& calib);
  // Processes one rectified stereo pair (CV_8UC1 left/right). Never throws on bad images:
  // they come back with status kBadInput, dt = 0 and zero motion.
  Odometry Step(const io::StereoPair& pair);

  // Diagnostics: aligns the next pair against the current reference from the guess T_last_cur
  // (e.g. the ground-truth motion), without changing any state: tells a wrong basin (the
  // guess converges to a better alignment than Step's) from an ambiguous image.
  TrackResult ProbeAlignment(const io::StereoPair& pair,
                             const Eigen::Isometry3d& T_last_cur_guess) const;

  // Pose of the last processed frame in the VO world frame (camera 0 of the first frame).
  const Eigen::Isometry3d& T_w_c() const { return T_w_last_; }
  std::size_t num_keyframes_created() const { return keyframes_created_; }
  std::size_t window_size() const { return window_.size(); }
  const std::deque<std::shared_ptr<Keyframe>>& window() const { return window_; }
  // Diagnostics of the last tracked frame.
  const TrackResult& last_track() const { return last_track_; }
  // Statistics of the last window optimisation.
  const WindowStats& last_window_stats() const { return last_window_stats_; }
  // The keyframe the last frame was tracked against (for DiagnoseDepths); whether the last
  // frame became a keyframe.
  const std::shared_ptr<const Keyframe>& last_reference() const { return last_reference_; }
  bool last_was_keyframe() const { return last_was_keyframe_; }
  // Which motion guess the last frame's alignment started from (0 = constant velocity or the
  // first of the init fan, 1 = no motion, ...; -1 before tracking).
  int last_guess() const { return last_guess_; }
  // Affine brightness of the right camera w.r.t. the left (window estimate).
  double right_a() const { return optimizer_.right_a(); }
  double right_b() const { return optimizer_.right_b(); }
  // px added to new keyframes' measured disparities (configured, or the window's estimate).
  double disparity_offset() const { return optimizer_.disparity_offset(); }
  // px, the right image's row offset applied to new keyframes (configured, or estimated).
  double vertical_offset() const { return vertical_offset_; }

 private:
  enum class InputCheck { kOk, kBad };
  InputCheck CheckInput(const io::StereoPair& pair) const;
  std::shared_ptr<Keyframe> MakeKeyframe(const io::StereoPair& pair, Pyramid left,
                                         const Eigen::Isometry3d& T_w_c, double a, double b) const;
  bool TrackingHealthy(const TrackResult& r, const Eigen::Isometry3d& T_last_cur, double dt) const;
  TrackResult TrackFrame(const Pyramid& left);
  void AddKeyframe(std::shared_ptr<Keyframe> kf);
  // The window optimisation of the newest keyframe, then the tracker's reference from it.
  void OptimizeWindow();
  // Online vertical offset: while estimating, updates vertical_offset_ from kf's matches and
  // returns kf re-made with it when it changed.
  std::shared_ptr<Keyframe> CalibrateVerticalOffset(const io::StereoPair& pair,
                                                    std::shared_ptr<Keyframe> kf);
  void Reinitialise(const io::StereoPair& pair, Pyramid left, Odometry* odo);

  VoOptions options_;
  io::StereoCalib calib_;
  PinholeCamera camera_;
  FrameTracker tracker_;
  WindowOptimizer optimizer_;
  float vertical_offset_ = 0;                    ///< px, see StereoOptions::vertical_offset
  std::vector<double> vertical_offset_samples_;  ///< per-keyframe estimates so far
  std::deque<std::shared_ptr<Keyframe>> window_;
  bool window_pending_ = false;  ///< the newest keyframe's optimisation waits (window.defer)

  bool has_frame_ = false;      ///< a frame has been processed (time and pose are set)
  int width_ = 0, height_ = 0;  ///< image size fixed by the first good frame
  std::int64_t last_t_ns_ = 0;
  cv::Mat last_left_;  ///< for repeated-frame detection
  Eigen::Isometry3d T_w_last_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_last_motion_ =
      Eigen::Isometry3d::Identity();  ///< T_prev_cur of the last frame
  bool has_motion_prior_ = false;     ///< T_last_motion_ comes from a tracked frame
  double last_a_ = 0, last_b_ = 0;    ///< relative affine of the last frame w.r.t. the reference
  double last_mean_ = 0;              ///< mean grey of the last left image (exposure jumps)
  TrackResult last_track_;
  WindowStats last_window_stats_;
  std::shared_ptr<const Keyframe> last_reference_;
  bool last_was_keyframe_ = false;
  int last_guess_ = -1;
  std::size_t keyframes_created_ = 0;
};

// The paper's velocity formulas on a relative motion T_prev_cur over dt seconds:
// omega = atan2(R(2,0), sqrt(R(2,1)^2 + R(2,2)^2)) / dt (positive = turning left for KITTI's
// camera, x right, y down, z forward), v = sqrt(t_x^2 + t_z^2) / dt, signed by t_z (reversing).
void VelocityFromMotion(const Eigen::Isometry3d& T_prev_cur, double dt, double* v, double* omega);

// Integrates odometry into T_w_c poses, one per message (first = identity); vo_poses.txt.
io::Poses IntegrateOdometry(const std::vector<Odometry>& odometry);
inline Eigen::Isometry3d Integrate(const Eigen::Isometry3d& T_w_prev, const Odometry& odo) {
  return T_w_prev * odo.T_prev_cur;
}

}  // namespace cogmap::vo
