#pragma once
// Geometric verification of a recognised view (issue "Metric loop closure"): a view cell keeps
// ORB keypoints of the frame that created it with their stereo depth; when a later frame's
// template matches the cell, the stored 3-D points are registered to the current frame's
// keypoints (PnP + RANSAC, then Levenberg-Marquardt on the inliers); cameras are io::StereoCalib.
// The result is the pose of the current camera in the stored view's camera frame with its
// covariance, or a refusal that says why: a template match alone is a hypothesis, the registration
// makes it a measurement.
#include <cogmap/config/reader.h>
#include <cogmap/io/kitti.h>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace cogmap::localview {

// Which ORB corners are refined to sub-pixel (cv::cornerSubPix, 3 us each): every detected
// one; only those a computation uses (a new cell's stored subset before its stereo depth, and
// the current frame's matches before the final refinement); or none.
enum class CornerRefinement { kAll, kUsed, kNone };
// The PnP solver inside RANSAC: EPnP on 5 points or AP3P on 4 (fewer hypotheses to find an
// all-inlier sample, each cheaper), both in cv::solvePnPRansac; or AP3P on 3 points in our own
// loop that draws its samples from the best descriptor matches first (PROSAC, Chum & Matas
// 2005) and scores every solution without OpenCV's per-hypothesis overhead. The pose is refined
// on the guided matches either way.
enum class RansacSolver { kEpnp, kAp3p, kProsac };

struct GeometryOptions {
  bool verify = true;       ///< false: template matching only (re-activations unverified)
  int max_features = 1000;  ///< ORB keypoints detected per left image
  int max_stored = 300;     ///< keypoints with stereo depth kept per view cell (best first)
  int fast_threshold = 20;  ///< ORB's FAST threshold
  int orb_levels = 4;       ///< ORB pyramid levels (scale 1.2): revisits are metres apart
  // A verification first registers the current frame's quick keypoints (fewer levels, a higher
  // FAST threshold, fewer corners: a third of the cost); only a match they do not verify is
  // registered again with the full set above. quick_levels 0: the full set only.
  int quick_levels = 2;           ///< ORB pyramid levels of the quick keypoints (0 = off)
  int quick_fast_threshold = 40;  ///< ... their FAST threshold
  int quick_features = 600;       ///< ... and how many (as max_features)
  CornerRefinement refine_corners = CornerRefinement::kUsed;  ///< old default: kAll
  int stereo_patch = 9;                                       ///< stereo block size, px (odd)
  double min_depth_m = 3.0;        ///< stereo search range: nearest depth, m
  double max_depth_m = 80.0;       ///< ... and farthest (a farther depth is too uncertain)
  int store_every = 3;             ///< a new cell stores keypoints only if no cell of the last
                                   ///< store_every - 1 frames did (a match of a cell without
                                   ///< keypoints is verified against the nearest cell with them)
  double stereo_max_cost = 0.2;    ///< 1 - ZNCC of the best disparity above which refused
  double stereo_uniqueness = 0.8;  ///< best cost < ratio * best cost outside +-2 px
  double match_ratio = 0.8;        ///< descriptor ratio test (best < ratio * second)
  int max_hamming = 64;            ///< descriptor distance above which a match is dropped
  double guided_radius_px = 6.0;   ///< after RANSAC: search radius around each projected point
  int max_hamming_guided = 80;     ///< ... and the descriptor distance accepted there
  double ransac_reprojection_px = 2.0;  ///< RANSAC inlier threshold
  int ransac_iterations = 200;          ///< RANSAC hypotheses (at most; fewer when confident)
  RansacSolver ransac_solver = RansacSolver::kProsac;  ///< before: kAp3p, first: kEpnp
  int min_inliers = 24;                                ///< fewer inliers: not verified
  double min_inlier_ratio = 0.25;   ///< inliers / matches below this: not verified
  double max_rms_px = 1.5;          ///< reprojection RMS of the inliers above this: refused
  double max_translation_m = 20.0;  ///< a larger measured displacement is implausible
  double max_height_m = 2.0;        ///< |vertical displacement| above this is implausible
  double max_tilt_rad = 0.15;       ///< |relative pitch| or |roll| above this: implausible
};
void ReadOptions(config::Reader& r, GeometryOptions* o);

// Keypoints of one frame, strongest first, with ORB descriptor rows. A frame's own keypoints
// (ExtractFeatures) have no `points` but keep their `image` (shared, not copied) so that the
// corners a registration uses can be refined; a stored view's (StoredFeatures) have the stereo
// point (camera frame, m) of every keypoint and no image.
struct ViewFeatures {
  std::vector<cv::Point2f> pixels;
  std::vector<cv::Point3f> points;
  cv::Mat descriptors;
  cv::Mat image;
  std::size_t size() const { return pixels.size(); }
};

// ORB keypoints of a left image (CV_8UC1), strongest first, without depth (refined to sub-pixel
// only with CornerRefinement::kAll): what a frame needs to be registered to a stored view.
// Deterministic.
ViewFeatures ExtractFeatures(const cv::Mat& left, const GeometryOptions& o);
// The quick keypoints of a left image for a first verification attempt (GeometryOptions::
// quick_*): as ExtractFeatures, on quick_levels levels.
ViewFeatures ExtractQuickFeatures(const cv::Mat& left, const GeometryOptions& o);
// What a new view cell stores: the strongest max_stored keypoints of `f` that get a stereo
// depth by ZNCC block matching along the row of `right` (with CornerRefinement::kUsed refined
// to sub-pixel first; kAll refined them on extraction).
ViewFeatures StoredFeatures(const ViewFeatures& f, const cv::Mat& left, const cv::Mat& right,
                            const io::StereoCalib& cam, const GeometryOptions& o);

struct Registration {
  bool ok = false;
  std::string reason;  ///< why it was refused (empty when ok)
  Eigen::Isometry3d T_view_cur = Eigen::Isometry3d::Identity();
  int matches = 0;
  int inliers = 0;
  double rms_px = 0.0;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  ///< t, r
};

// Registers the stored view's 3-D points (`stored`, all with depth) to `current`'s keypoints.
Registration Register(const ViewFeatures& stored, const ViewFeatures& current,
                      const io::StereoCalib& cam, const GeometryOptions& o);

// Compact binary form of stored features (little-endian floats and descriptor bytes) for the
// local view state. FeaturesFromBytes throws std::runtime_error on inconsistent sizes.
void FeaturesToBytes(const ViewFeatures& f, std::string* points, std::string* descriptors);
ViewFeatures FeaturesFromBytes(const std::string& points, const std::string& descriptors);

}  // namespace cogmap::localview
