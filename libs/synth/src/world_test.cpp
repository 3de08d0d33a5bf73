#include <cogmap/synth/city_route.h>
#include <cogmap/synth/world.h>
#include <gtest/gtest.h>

#include <cstdio>

#include "test_util.h"

namespace cogmap::synth {
namespace {

const Route& City() {
  static const Route route = MakeCityRoute(CityOptions{}, WorldOptions{}.camera_height);
  return route;
}

TEST(World, ObjectsKeepClearOfEveryRoutePoint) {
  WorldOptions o;
  const World world(City().poses, o);
  ASSERT_GT(world.shapes().size(), 300u);
  int buildings = 0, trees = 0, cars = 0, poles = 0;
  for (const auto& s : world.shapes()) {
    EXPECT_GE(world.ShapeClearance(s), o.clearance - 1e-3) << "shape at " << s.cx << ", " << s.cz;
    buildings += s.material == Material::kBuilding;
    trees += s.material == Material::kCrown;
    cars += s.material == Material::kCar;
    poles += s.material == Material::kPole;
  }
  EXPECT_GT(buildings, 50);
  EXPECT_GT(trees, 20);
  EXPECT_GT(cars, 20);
  EXPECT_GT(poles, 20);
}

TEST(World, GroundIsCameraHeightBelowTheRoute) {
  WorldOptions o;
  const World world(City().poses, o);
  for (std::size_t i = 0; i < City().poses.size(); i += 7) {
    const Eigen::Vector3d p = City().poses[i].translation();
    const float below = world.GroundY(static_cast<float>(p.x()), static_cast<float>(p.z())) -
                        static_cast<float>(p.y());
    EXPECT_NEAR(below, o.camera_height, 0.05) << "frame " << i;
    EXPECT_LT(world.RouteDistance(static_cast<float>(p.x()), static_cast<float>(p.z())), 0.6f);
  }
}

TEST(World, LayoutIsDeterministicAndSeeded) {
  WorldOptions o;
  const World a(City().poses, o), b(City().poses, o);
  ASSERT_EQ(a.shapes().size(), b.shapes().size());
  for (std::size_t i = 0; i < a.shapes().size(); ++i) {
    EXPECT_EQ(a.shapes()[i].cx, b.shapes()[i].cx);
    EXPECT_EQ(a.shapes()[i].style, b.shapes()[i].style);
  }
  o.seed = 2;
  const World c(City().poses, o);
  bool differs = c.shapes().size() != a.shapes().size();
  for (std::size_t i = 0; !differs && i < a.shapes().size(); ++i)
    differs = a.shapes()[i].cx != c.shapes()[i].cx;
  EXPECT_TRUE(differs);
}

TEST(World, TraceFindsBoxAndGround) {
  Shape wall;
  wall.cx = 0;
  wall.cz = 20;
  wall.half_x = 3;
  wall.half_z = 0.5f;
  wall.y_top = -6;
  wall.y_bottom = 2;
  WorldOptions o;
  o.building_density = 0;
  o.tree_density = 0;
  o.car_density = 0;
  o.pole_spacing = 1000;
  const World world(testing::StraightRoute(5, 1.0), o, {wall});
  // Straight ahead: the wall's near face at z = 19.5.
  Hit h = world.Trace({0, 0, 0}, {0, 0, 1}, 200);
  ASSERT_EQ(h.kind, HitKind::kShape);
  EXPECT_NEAR(h.t, 19.5, 1e-3);
  EXPECT_NEAR(h.normal.z(), -1, 1e-5);
  // Downwards at 45 deg: the flat ground 1.65 m below.
  h = world.Trace({0, 0, 0}, {0, 1, 1}, 200);
  ASSERT_EQ(h.kind, HitKind::kGround);
  EXPECT_NEAR(h.t, 1.65, 1e-3);
  // Upwards: sky.
  EXPECT_EQ(world.Trace({0, 0, 0}, {0, -1, 1}, 200).kind, HitKind::kSky);
}

TEST(World, ImageOriginBoundsDoNotChangeAnyHit) {
  // ImageOrigin adds a horizon bound and a free radius that let rays skip parts of the grid
  // walk; every hit must stay exactly the one found without them.
  const World world(City().poses, WorldOptions{});
  int sky_skipped = 0, rays = 0;
  for (std::size_t i = 0; i < City().poses.size(); i += 397) {
    const Eigen::Isometry3d& T = City().poses[i];
    const Eigen::Matrix3f R = T.linear().cast<float>();
    for (const Eigen::Vector3f& o :
         {Eigen::Vector3f(T.translation().cast<float>()),
          Eigen::Vector3f(T.translation().cast<float>() + R * Eigen::Vector3f(0.54f, 0, 0))}) {
      const RayOrigin plain = world.Origin(o), image = world.ImageOrigin(o);
      ASSERT_FALSE(image.horizon.empty());
      EXPECT_GT(image.free_radius, 1.0f);
      for (int v = 0; v < 376; v += 5) {
        for (int u = 0; u < 1241; u += 7) {
          const Eigen::Vector3f d =
              R * Eigen::Vector3f((u - 607.2f) / 718.9f, (v - 185.2f) / 718.9f, 1.0f);
          const float t_max = 220.0f / d.norm();
          const Hit a = world.Trace(plain, d, t_max), b = world.Trace(image, d, t_max);
          ASSERT_EQ(a.kind, b.kind) << "pose " << i << " pixel " << u << ", " << v;
          ASSERT_EQ(a.t, b.t);
          ASSERT_EQ(a.shape, b.shape);
          ASSERT_EQ(a.face, b.face);
          ++rays;
          sky_skipped += a.kind == HitKind::kSky && world.RisingLimit(image, d) < 0;
        }
      }
    }
  }
  std::printf("%d rays, %d sky rays skip the walk\n", rays, sky_skipped);
  EXPECT_GT(sky_skipped, rays / 50);
}

TEST(World, RejectsEmptyRoute) { EXPECT_THROW(World({}, WorldOptions{}), std::invalid_argument); }

}  // namespace
}  // namespace cogmap::synth
