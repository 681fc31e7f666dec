// PnP on the cuboid corners with OpenCV (SPEC 3: iterative LM, EPnP start below
// 6 corners, z > 0) and the first-order pose covariance from the corner stds.
#include "centerpose_track/core/cuboid_pnp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <opencv2/calib3d.hpp>

namespace centerpose_track {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d S;
  S << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return S;
}

Eigen::Isometry3d poseFromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  const Eigen::Vector3d r(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const double angle = r.norm();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (angle > 0.0) T.linear() = Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
  T.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return T;
}

void rvecTvecFromPose(const Eigen::Isometry3d& T, cv::Mat* rvec, cv::Mat* tvec) {
  const Eigen::AngleAxisd aa(T.linear());
  const Eigen::Vector3d r = aa.angle() * aa.axis();
  *rvec = (cv::Mat_<double>(3, 1) << r.x(), r.y(), r.z());
  const Eigen::Vector3d& t = T.translation();
  *tvec = (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
}

bool finitePose(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

// The used corners as OpenCV point lists over fixed buffers (no allocation).
struct Correspondences {
  std::array<cv::Point3d, kNumCorners> object;
  std::array<cv::Point2d, kNumCorners> image;
  std::array<int, kNumCorners> corner;  // corner index of each correspondence
  int n = 0;
  double spread_px = 0.0;  // rms distance of the image points from their mean
  cv::Mat objectMat() { return cv::Mat(n, 1, CV_64FC3, object.data()); }
  cv::Mat imageMat() { return cv::Mat(n, 1, CV_64FC2, image.data()); }
};

// A candidate solution: valid if finite, centre and used corners in front of
// the camera, and fitting the corners better than a single point would (rms
// under half their spread): a box sent towards infinity projects to a point,
// and collapsed or degenerate corners can pull the solver there.
constexpr double kMaxRmsOverSpread = 0.5;
struct Candidate {
  bool valid = false;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  double rms_px = std::numeric_limits<double>::infinity();
};

Candidate evaluate(const Eigen::Isometry3d& T, const Correspondences& c, const CameraIntrinsics& camera) {
  Candidate out;
  out.T = T;
  if (!finitePose(T) || !(T.translation().z() > 0.0)) return out;
  double sum_sq = 0.0;
  for (int k = 0; k < c.n; ++k) {
    const Eigen::Vector3d p = T * Eigen::Vector3d(c.object[k].x, c.object[k].y, c.object[k].z);
    Eigen::Vector2d px;
    if (!camera.project(p, &px)) return out;
    sum_sq += (px - Eigen::Vector2d(c.image[k].x, c.image[k].y)).squaredNorm();
  }
  out.rms_px = std::sqrt(sum_sq / c.n);
  out.valid = std::isfinite(out.rms_px) && out.rms_px < kMaxRmsOverSpread * c.spread_px;
  return out;
}

enum class Start { kGuess, kIterative, kEpnp, kSqpnp };

Candidate runOpenCv(Start start, Correspondences& c, const CameraIntrinsics& camera,
                    const cv::Mat& K, const cv::Mat& dist, const Eigen::Isometry3d* guess) {
  cv::Mat rvec, tvec;
  try {
    const cv::Mat object = c.objectMat(), image = c.imageMat();
    if (start == Start::kGuess) {
      rvecTvecFromPose(*guess, &rvec, &tvec);
      if (!cv::solvePnP(object, image, K, dist, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE)) return {};
    } else if (start == Start::kIterative) {
      if (!cv::solvePnP(object, image, K, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) return {};
    } else {
      const int method = start == Start::kEpnp ? cv::SOLVEPNP_EPNP : cv::SOLVEPNP_SQPNP;
      if (!cv::solvePnP(object, image, K, dist, rvec, tvec, false, method)) return {};
      cv::solvePnPRefineLM(object, image, K, dist, rvec, tvec);
    }
  } catch (const cv::Exception&) {
    return {};  // degenerate input (e.g. collinear corners)
  }
  if (rvec.type() != CV_64F) rvec.convertTo(rvec, CV_64F);
  if (tvec.type() != CV_64F) tvec.convertTo(tvec, CV_64F);
  return evaluate(poseFromRvecTvec(rvec, tvec), c, camera);
}

bool better(const Candidate& a, const Candidate& b) { return a.valid && (!b.valid || a.rms_px < b.rms_px); }

}  // namespace

bool reprojectionJacobian(const CameraIntrinsics& camera, const Eigen::Isometry3d& T_camera_object,
                          const Eigen::Vector3d& p_object, Eigen::Vector2d* pixel,
                          Eigen::Matrix<double, 2, 6>* jacobian) {
  const Eigen::Vector3d a = T_camera_object.linear() * p_object;  // object offset, camera axes
  const Eigen::Vector3d p = a + T_camera_object.translation();
  if (!camera.project(p, pixel)) return false;
  Eigen::Matrix<double, 2, 3> J_point;  // d pixel / d p_camera
  if (!camera.hasDistortion()) {
    const double iz = 1.0 / p.z();
    J_point << camera.fx * iz, 0.0, -camera.fx * p.x() * iz * iz,  //
        0.0, camera.fy * iz, -camera.fy * p.y() * iz * iz;
  } else {
    const double h = 1e-6 * std::max(1.0, p.norm());
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d step = Eigen::Vector3d::Zero();
      step[k] = h;
      Eigen::Vector2d plus, minus;
      if (!camera.project(p + step, &plus) || !camera.project(p - step, &minus)) return false;
      J_point.col(k) = (plus - minus) / (2.0 * h);
    }
  }
  // d p / d(dt) = I, d p / d(dtheta) = -[a]x.
  jacobian->leftCols<3>() = J_point;
  jacobian->rightCols<3>() = -J_point * skew(a);
  return true;
}

Eigen::Matrix<double, 6, 6> poseCovariance(const CameraIntrinsics& camera,
                                           const Eigen::Isometry3d& T_camera_object,
                                           const Eigen::Vector3d& dimensions_rel,
                                           const CornerArray& sigma_px, const CornerMask& use) {
  const Keypoints3d points = cuboidKeypoints(dimensions_rel);
  Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> JtRJ = Eigen::Matrix<double, 6, 6>::Zero();
  const Eigen::Matrix<double, 6, 6> unknown = kUnknownPoseVariance * Eigen::Matrix<double, 6, 6>::Identity();
  for (int i = 0; i < kNumCorners; ++i) {
    if (!use[i]) continue;
    Eigen::Vector2d px;
    Eigen::Matrix<double, 2, 6> J;
    if (!reprojectionJacobian(camera, T_camera_object, points[i + 1], &px, &J)) return unknown;
    const Eigen::Vector2d var = sigma_px[i].cwiseAbs2();
    JtJ.noalias() += J.transpose() * J;
    JtRJ.noalias() += J.transpose() * var.asDiagonal() * J;
  }
  // A^-1 B A^-1 through one factorisation of A = J^T J.
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(JtJ);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 1e-12 * JtJ.diagonal().maxCoeff()).all())
    return unknown;
  const Eigen::Matrix<double, 6, 6> A_inv = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
  Eigen::Matrix<double, 6, 6> cov = A_inv * JtRJ * A_inv;
  cov = 0.5 * (cov + cov.transpose());
  return cov.allFinite() ? cov : unknown;
}

CuboidPose CuboidPnP::solve(const CornerArray& corner_px, const CornerArray& sigma_px, const CornerMask& use,
                            const Eigen::Vector3d& dimensions_rel, const CameraIntrinsics& camera,
                            const CuboidPose* initial_guess) const {
  CuboidPose pose;
  if (!camera.isValid() || !dimensions_rel.allFinite() || !(dimensions_rel.array() > 0.0).all()) return pose;

  // 1. The usable corners.
  const Keypoints3d points = cuboidKeypoints(dimensions_rel);
  Correspondences c;
  CornerMask used{};
  double sum_var = 0.0;
  for (int i = 0; i < kNumCorners; ++i) {
    if (!use[i] || !corner_px[i].allFinite() || !sigma_px[i].allFinite()) continue;
    const Eigen::Vector3d& X = points[i + 1];
    c.object[c.n] = cv::Point3d(X.x(), X.y(), X.z());
    c.image[c.n] = cv::Point2d(corner_px[i].x(), corner_px[i].y());
    c.corner[c.n] = i;
    ++c.n;
    used[i] = true;
    sum_var += sigma_px[i].squaredNorm();
  }
  if (c.n < std::max(min_corners_, 4)) return pose;
  Eigen::Vector2d mean_px = Eigen::Vector2d::Zero();
  for (int k = 0; k < c.n; ++k) mean_px += Eigen::Vector2d(c.image[k].x, c.image[k].y) / c.n;
  for (int k = 0; k < c.n; ++k)
    c.spread_px += (Eigen::Vector2d(c.image[k].x, c.image[k].y) - mean_px).squaredNorm() / c.n;
  c.spread_px = std::sqrt(c.spread_px);
  // A result this far off is a wrong basin, worth a second start.
  const double retry_rms_px = std::max(retry_rms_px_, 3.0 * std::sqrt(sum_var / c.n));

  const cv::Mat K(camera.K());
  const cv::Mat dist = camera.distortionCoeffs();
  const Start cold = c.n >= epnp_below_ ? Start::kIterative : Start::kEpnp;

  // 2. Warm start from the guess, or a cold start.
  const bool warm = initial_guess && initial_guess->valid && finitePose(initial_guess->T_camera_object) &&
                    initial_guess->T_camera_object.translation().z() > 0.0;
  // 3. Further starts while the best result is invalid or far off: cold after a
  // warm start, EPnP after iterative, and last SQPnP (globally optimal; OpenCV's
  // EPnP is poor on 4 coplanar corners, e.g. one face).
  std::array<Start, 4> starts;
  int num_starts = 0;
  if (warm) starts[num_starts++] = Start::kGuess;
  starts[num_starts++] = cold;
  if (cold == Start::kIterative) starts[num_starts++] = Start::kEpnp;
  starts[num_starts++] = Start::kSqpnp;
  Candidate best;
  for (int k = 0; k < num_starts; ++k) {
    const Candidate candidate =
        runOpenCv(starts[k], c, camera, K, dist, warm ? &initial_guess->T_camera_object : nullptr);
    if (better(candidate, best)) best = candidate;
    if (best.valid && best.rms_px <= retry_rms_px) break;
  }
  if (!best.valid) return pose;

  // 4. Result.
  pose.valid = true;
  pose.T_camera_object = best.T;
  pose.reprojection_error_px = best.rms_px;
  pose.num_corners_used = c.n;
  pose.covariance = poseCovariance(camera, best.T, dimensions_rel, sigma_px, used);
  return pose;
}

namespace {

// Parameters of the dimension refinement around (T0, d0): rotation increment
// (about the camera axes), translation increment, log width and log depth ratio.
using RefineParams = Eigen::Matrix<double, 8, 1>;

void applyRefine(const RefineParams& x, const Eigen::Isometry3d& T0, const Eigen::Vector3d& d0,
                 Eigen::Isometry3d* T, Eigen::Vector3d* d) {
  const Eigen::Vector3d w = x.head<3>();
  const double angle = w.norm();
  Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();
  if (angle > 0.0) dR = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  *T = Eigen::Isometry3d::Identity();
  T->linear() = dR * T0.linear();
  T->translation() = T0.translation() + x.segment<3>(3);
  *d = Eigen::Vector3d(d0.x() * std::exp(x(6)), d0.y(), d0.z() * std::exp(x(7)));
}

// Whitened residuals (2 per used corner, then the two dimension priors); false
// when a used corner falls behind the camera.
bool refineResiduals(const RefineParams& x, const Eigen::Isometry3d& T0, const Eigen::Vector3d& d0,
                     const Eigen::Vector2d& prior_log_sigma, const CornerArray& corner_px,
                     const CornerArray& sigma_px, const CornerMask& used, const CameraIntrinsics& camera,
                     Eigen::VectorXd* r) {
  Eigen::Isometry3d T;
  Eigen::Vector3d d;
  applyRefine(x, T0, d0, &T, &d);
  const Keypoints3d points = cuboidKeypoints(d);
  int row = 0;
  for (int i = 0; i < kNumCorners; ++i) {
    if (!used[i]) continue;
    const Eigen::Vector3d p = T * points[i + 1];
    Eigen::Vector2d px;
    if (!(p.z() > 0.0) || !camera.project(p, &px)) return false;
    (*r)(row++) = (px.x() - corner_px[i].x()) / sigma_px[i].x();
    (*r)(row++) = (px.y() - corner_px[i].y()) / sigma_px[i].y();
  }
  (*r)(row++) = x(6) / prior_log_sigma.x();
  (*r)(row++) = x(7) / prior_log_sigma.y();
  return true;
}

}  // namespace

bool CuboidPnP::refineDimensions(const CornerArray& corner_px, const CornerArray& sigma_px, const CornerMask& use,
                                 const CameraIntrinsics& camera, CuboidPose* pose, Eigen::Vector3d* dimensions_rel,
                                 Eigen::Vector3d* dimensions_sigma) const {
  if (!pose || !pose->valid || !dimensions_rel || !dimensions_sigma) return false;
  const Eigen::Vector3d d0 = *dimensions_rel;
  if (!d0.allFinite() || !(d0.array() > 0.0).all()) return false;
  // 1. The used corners (those solve() would use) and the prior's std in log units.
  CornerMask used{};
  int n = 0;
  for (int i = 0; i < kNumCorners; ++i) {
    used[i] = use[i] && corner_px[i].allFinite() && sigma_px[i].allFinite() && (sigma_px[i].array() > 0.0).all();
    n += used[i];
  }
  if (n < std::max(min_corners_, 4)) return false;
  Eigen::Vector2d prior_log_sigma(dimensions_sigma->x() / d0.x(), dimensions_sigma->z() / d0.z());
  if (!prior_log_sigma.allFinite() || !(prior_log_sigma.array() > 0.0).all()) return false;
  prior_log_sigma = prior_log_sigma.cwiseMax(1e-3);

  // 2. Levenberg-Marquardt, Jacobian by central differences (8 parameters).
  const Eigen::Isometry3d T0 = pose->T_camera_object;
  const int m = 2 * n + 2;
  auto residuals = [&](const RefineParams& x, Eigen::VectorXd* r) {
    return refineResiduals(x, T0, d0, prior_log_sigma, corner_px, sigma_px, used, camera, r);
  };
  RefineParams x = RefineParams::Zero();
  Eigen::VectorXd r(m), r_plus(m), r_minus(m), r_try(m);
  if (!residuals(x, &r)) return false;
  const double start_cost = r.squaredNorm();
  double cost = start_cost, lambda = 1e-3;
  const double scale_t = std::max(T0.translation().norm(), 1e-6);
  Eigen::Matrix<double, Eigen::Dynamic, 8> J(m, 8);
  Eigen::Matrix<double, 8, 8> H = Eigen::Matrix<double, 8, 8>::Identity();
  bool converged = false;
  for (int iteration = 0; iteration < 30 && !converged; ++iteration) {
    for (int k = 0; k < 8; ++k) {
      const double h = (k >= 3 && k < 6) ? 1e-6 * scale_t : 1e-6;
      RefineParams xp = x, xm = x;
      xp(k) += h;
      xm(k) -= h;
      if (!residuals(xp, &r_plus) || !residuals(xm, &r_minus)) return false;
      J.col(k) = (r_plus - r_minus) / (2.0 * h);
    }
    H = J.transpose() * J;
    const RefineParams g = J.transpose() * r;
    bool improved = false;
    while (lambda < 1e8) {
      Eigen::Matrix<double, 8, 8> A = H;
      A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
      const RefineParams step = A.ldlt().solve(-g);
      if (!step.allFinite()) break;
      const RefineParams x_try = x + step;
      if (residuals(x_try, &r_try) && r_try.squaredNorm() < cost) {
        const double gain = cost - r_try.squaredNorm();
        x = x_try;
        r = r_try;
        cost = r.squaredNorm();
        lambda = std::max(lambda * 0.3, 1e-9);
        improved = true;
        converged = gain < 1e-10 * (1.0 + cost);
        break;
      }
      lambda *= 10.0;
    }
    if (!improved) break;
  }
  if (!(cost < start_cost) || !x.allFinite()) return false;

  // 3. Result: pose, dimensions, the dimensions' posterior std (Gauss-Newton
  // covariance of the log ratios), and the pose covariance at the new shape.
  Eigen::Isometry3d T;
  Eigen::Vector3d d;
  applyRefine(x, T0, d0, &T, &d);
  const Eigen::Matrix<double, 8, 8> cov = H.ldlt().solve(Eigen::Matrix<double, 8, 8>::Identity());
  if (!cov.allFinite() || !(cov(6, 6) > 0.0) || !(cov(7, 7) > 0.0)) return false;
  double sum_sq = 0.0;
  const Keypoints3d points = cuboidKeypoints(d);
  for (int i = 0; i < kNumCorners; ++i) {
    if (!used[i]) continue;
    Eigen::Vector2d px;
    camera.project(T * points[i + 1], &px);
    sum_sq += (px - corner_px[i]).squaredNorm();
  }
  pose->T_camera_object = T;
  pose->reprojection_error_px = std::sqrt(sum_sq / n);
  pose->num_corners_used = n;
  pose->covariance = poseCovariance(camera, T, d, sigma_px, used);
  *dimensions_rel = d;
  *dimensions_sigma = Eigen::Vector3d(d.x() * std::sqrt(cov(6, 6)), dimensions_sigma->y(), d.z() * std::sqrt(cov(7, 7)));
  return true;
}

}  // namespace centerpose_track
