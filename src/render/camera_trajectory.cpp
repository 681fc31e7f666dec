// Hand-held camera trajectory (issue 3): orbit + distance/height changes +
// aim wander + roll + hand jitter, each a small sum of sinusoids drawn once.
#include "centerpose_track/render/camera_trajectory.h"

#include <algorithm>
#include <cmath>

namespace centerpose_track {
namespace render {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Eigen::Matrix3d lookAt(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  const Eigen::Vector3d z = (to - from).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();  // looking straight down
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // points down in the image
  Eigen::Matrix3d R;
  R << x, y, z;
  return R;
}
}  // namespace

double CameraTrajectory::Wave::at(double t) const { return amplitude * std::sin(2 * kPi * frequency_hz * t + phase); }

CameraTrajectory::CameraTrajectory(const Eigen::Vector3d& target_world, double target_radius_m,
                                   const TrajectoryOptions& o, Rng& rng)
    : target_(target_world), target_radius_(target_radius_m), static_(o.static_camera) {
  auto wave = [&rng](double amp_lo, double amp_hi, double f_lo, double f_hi) {
    Wave w;
    w.amplitude = rng.uniform(amp_lo, amp_hi);
    w.frequency_hz = rng.uniform(f_lo, f_hi);
    w.phase = rng.uniform(0, 2 * kPi);
    return w;
  };
  // Mean distance from the fill fraction of the vertical field of view.
  const double fill = rng.uniform(o.min_fill, o.max_fill);
  distance_m_ = std::max(o.min_distance_m, target_radius_m / std::tan(0.5 * fill * o.vertical_fov_rad));
  azimuth0_ = rng.uniform(0, 2 * kPi);
  angular_speed_ = (rng.chance(0.5) ? 1.0 : -1.0) * rng.uniform(0.08, 0.45);  // rad/s
  elevation0_ = rng.uniform(12, 55) * kDeg;
  speed_wave_ = wave(0.02, 0.15, 0.05, 0.3);       // rad: speeding up and slowing down
  distance_wave_ = wave(0.05, 0.2, 0.03, 0.15);    // fraction of the distance
  elevation_wave_ = wave(2 * kDeg, 10 * kDeg, 0.03, 0.15);
  roll0_ = rng.uniform(-4, 4) * kDeg;
  roll_wave_ = wave(0.5 * kDeg, 3 * kDeg, 0.05, 0.3);
  for (int a = 0; a < 3; ++a) {
    aim_wave_[a] = wave(0.05 * target_radius_m, 0.3 * target_radius_m, 0.05, 0.3);
    // Hand tremor: two frequencies per axis, fractions of a degree and millimetres.
    jitter_rot_[a][0] = wave(0.05 * kDeg * o.jitter_scale, 0.35 * kDeg * o.jitter_scale, 0.5, 2.0);
    jitter_rot_[a][1] = wave(0.02 * kDeg * o.jitter_scale, 0.15 * kDeg * o.jitter_scale, 3.0, 8.0);
    jitter_pos_[a] = wave(0.0005 * o.jitter_scale, 0.004 * o.jitter_scale, 0.3, 2.0);
  }
}

Eigen::Isometry3d CameraTrajectory::T_world_camera(double t) const {
  if (static_) t = 0.0;
  // 1. Position on the orbit.
  const double azimuth = azimuth0_ + angular_speed_ * t + speed_wave_.at(t);
  const double distance = distance_m_ * (1.0 + distance_wave_.at(t));
  const double elevation = std::clamp(elevation0_ + elevation_wave_.at(t), 5 * kDeg, 80 * kDeg);
  Eigen::Vector3d position = target_ + distance * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                                                 std::cos(elevation) * std::sin(azimuth),
                                                                 std::sin(elevation));
  position.z() = std::max(position.z(), 0.05);
  // 2. Aim: the target plus a slow wander (the operator does not frame perfectly).
  const Eigen::Vector3d aim = target_ + Eigen::Vector3d(aim_wave_[0].at(t), aim_wave_[1].at(t), 0.5 * aim_wave_[2].at(t));
  Eigen::Matrix3d R = lookAt(position, aim);
  // 3. Roll about the optical axis and hand jitter (rotation and translation).
  if (!static_) {
    const double roll = roll0_ + roll_wave_.at(t);
    Eigen::Vector3d jitter(0, 0, 0);
    for (int a = 0; a < 3; ++a) jitter[a] = jitter_rot_[a][0].at(t) + jitter_rot_[a][1].at(t);
    jitter.z() += roll;
    R = R * Eigen::AngleAxisd(jitter.norm(), jitter.norm() > 0 ? jitter.normalized() : Eigen::Vector3d::UnitZ())
                .toRotationMatrix();
    for (int a = 0; a < 3; ++a) position[a] += jitter_pos_[a].at(t);
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = position;
  return T;
}

double CameraTrajectory::maxHorizontalDistance() const {
  return distance_m_ * (1.0 + std::abs(distance_wave_.amplitude)) + 0.05;
}

}  // namespace render
}  // namespace centerpose_track
