#pragma once
// Stereo renderer: ray casts the World from the left camera (pose T_w_c, KITTI camera 0) and
// from the right camera at +baseline along the left camera's x axis, through pixel centres
// (pixel (u, v) is the ray ((u - cx) / fx, (v - cy) / fy, 1)), so the disparity of a point at
// depth Z is exactly fx * baseline / Z. Rows are rendered in parallel (TBB); every pixel is a
// pure function of (world, pose, frame index, seed), so output bytes do not depend on threads.
#include <cogmap/io/kitti.h>
#include <cogmap/synth/options.h>
#include <cogmap/synth/world.h>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <vector>

namespace cogmap::synth {

struct StereoFrame {
  cv::Mat left;   ///< CV_8UC1
  cv::Mat right;  ///< CV_8UC1
  cv::Mat depth;  ///< CV_32F left-camera depth Z in m (0 = sky), only when requested
};

// Per-frame affine brightness I' = gain * I + bias of the exposure drift model.
struct Exposure {
  float gain = 1;
  float bias = 0;
};

class StereoRenderer {
 public:
  StereoRenderer(std::shared_ptr<const World> world, const io::StereoCalib& calib,
                 const PhotometricOptions& photometric);

  // Renders frame `frame_index` (selects noise and exposure) with the left camera at T_w_c.
  // With T_w_prev (the previous frame's pose) and photometric motion_blur > 0 the images are
  // blurred by the motion during the shutter time.
  StereoFrame Render(std::uint64_t frame_index, const Eigen::Isometry3d& T_w_c,
                     bool with_depth = false, const Eigen::Isometry3d* T_w_prev = nullptr) const;
  // One camera (0 = left, 1 = right) at pose T_w_cam; depth (CV_32F) if non-null.
  cv::Mat RenderView(std::uint64_t frame_index, int camera, const Eigen::Isometry3d& T_w_cam,
                     cv::Mat* depth, const Eigen::Isometry3d* T_w_prev = nullptr) const;
  // Scene radiance (0..255, before exposure, vignetting and noise) seen along one ray; t is the
  // hit's ray parameter (0 for sky).
  float Radiance(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float footprint_per_t,
                 float* t) const {
    return Radiance(world_->Origin(o), d, footprint_per_t, t);
  }
  // As above from a precomputed origin (World::Origin, shared by the rays of an image).
  float Radiance(const RayOrigin& origin, const Eigen::Vector3f& d, float footprint_per_t,
                 float* t) const;

  Exposure ExposureAt(std::uint64_t frame_index) const;
  const io::StereoCalib& calib() const { return calib_; }
  const World& world() const { return *world_; }

 private:
  struct ShutterPose {  // one earlier camera pose during the exposure (motion blur)
    Eigen::Matrix3f R;
    RayOrigin origin;
  };
  std::vector<ShutterPose> ShutterPoses(const Eigen::Isometry3d& T_w_cam,
                                        const Eigen::Isometry3d* T_w_prev) const;
  float ShadeGround(const Eigen::Vector3f& p, float footprint) const;
  float ShadeShape(const Shape& s, const Hit& hit, const Eigen::Vector3f& p, float footprint) const;
  float ShadeSky(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float d_norm) const;

  std::shared_ptr<const World> world_;
  io::StereoCalib calib_;
  PhotometricOptions photo_;
  std::uint32_t texture_seed_;
};

}  // namespace cogmap::synth
