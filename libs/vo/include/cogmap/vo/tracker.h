#pragma once
// Keyframes and frame-to-keyframe direct image alignment (DSO's coarse tracker, with the
// 8-point pattern): Gauss-Newton / Levenberg-Marquardt on SE(3) plus relative affine brightness
// (a, b), coarse to fine over the image pyramid, Huber norm and gradient-dependent weights.
#include <cogmap/vo/image.h>

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

namespace cogmap::vo {

struct KeyframePoint {
  float u = 0, v = 0;       ///< host pixel, level 0
  float idepth = 0;         ///< inverse depth, 1/m (refined by the window optimisation)
  float idepth_stereo = 0;  ///< from static stereo; 0 for a far point (no measurable disparity)
};

struct Keyframe {
  std::uint64_t frame_seq = 0;
  std::int64_t t_ns = 0;
  Eigen::Isometry3d T_w_c = Eigen::Isometry3d::Identity();
  double a = 0, b = 0;  ///< affine brightness: I = exp(a) * I_0 + b w.r.t. the window's model
  Pyramid left;
  ImageLevel right;  ///< level 0 of the right image (static stereo residuals)
  std::vector<KeyframePoint> points;
  int candidates = 0;  ///< selected pixels before stereo matching (diagnostics)
};

struct TrackerOptions {
  int levels = 4;  ///< pyramid levels used for tracking (coarse to fine)
  std::vector<int> iterations = {5, 6, 8, 10};  ///< GN iterations, index = level (0 finest)
  float huber = 9.0f;                           ///< grey levels, Huber threshold
  float gradient_c = 50.0f;                     ///< c of the weight c^2 / (c^2 + |grad I|^2)
  float outlier_cutoff = 30.0f;                 ///< grey levels, residuals beyond are outliers
  float min_step = 1e-5f;                       ///< convergence: norm of the pose update
  /// Coarse levels (all but the finest) stop once an accepted step lowers the normalised energy
  /// by less than this fraction: they only have to bring the pose into the next level's basin,
  /// and near their minimum most LM steps are rejected (0: run all their iterations). Off: at
  /// 0.01 the whole synthetic 00 lost its sharp turns (config/vo.yaml).
  float coarse_min_improvement = 0.0f;
  int max_points_per_level = 2000;  ///< on coarse levels points are merged per pixel
};

struct TrackResult {
  Eigen::Isometry3d T_cur_ref = Eigen::Isometry3d::Identity();
  double a = 0, b = 0;          ///< relative affine: I_cur = exp(a) I_ref + b
  double rms = 0;               ///< rms residual of inliers on level 0, grey levels
  double inlier_fraction = 0;   ///< inlier residuals / residuals inside the image, level 0
  double visible_fraction = 0;  ///< points projecting into the image / reference points
  double flow_rms = 0;          ///< px, rms optical flow of the points (full motion)
  double flow_t_rms = 0;        ///< px, same with translation only (DSO's keyframe criterion)
  int residuals = 0;            ///< level-0 residuals inside the image
  /// rad, how well the image fixes the yaw (rotation about the camera's y axis): rms times the
  /// square root of the yaw entry of the inverse level-0 Hessian (all other parameters free)
  double yaw_sigma = 0;
};

class FrameTracker {
 public:
  explicit FrameTracker(const TrackerOptions& options) : options_(options) {}
  // Precomputes the per-level reference points of `kf` (its points and pyramid).
  void SetReference(const Keyframe& kf);
  bool HasReference() const { return !levels_.empty(); }
  // Aligns `frame` to the reference, starting from the given guess.
  TrackResult Track(const Pyramid& frame, const Eigen::Isometry3d& T_cur_ref_guess, double a_guess,
                    double b_guess) const;

 private:
  struct RefPoint {
    Eigen::Vector3f bearing;  ///< ((u-cx)/fx, (v-cy)/fy, 1) on its level
    float idepth;
    float u, v;
    std::array<float, kPatternSize> intensity;
    std::array<float, kPatternSize> weight;
  };
  struct Accumulator {
    Eigen::Matrix<double, 8, 8> H = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix<double, 8, 1> g = Eigen::Matrix<double, 8, 1>::Zero();
    double energy = 0;
    int residuals = 0;
    int inliers = 0;
    int visible = 0;
    double inlier_sq = 0;
  };
  void Linearize(int level, const ImageLevel& image, const Eigen::Isometry3d& T, double a, double b,
                 float cutoff, Accumulator* acc) const;
  void ComputeFlow(const Eigen::Isometry3d& T, TrackResult* r) const;

  TrackerOptions options_;
  std::vector<std::vector<RefPoint>> levels_;
  PinholeCamera camera0_;
};

}  // namespace cogmap::vo
