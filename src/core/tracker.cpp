// One tracking step per frame (SPEC 4.3-4.8): association, corner Kalman filter,
// dimension filter, confidence-gated PnP with a warm start from the last pose.
#include "centerpose_track/core/tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace centerpose_track {

namespace {

bool finiteDetection(const Detection& d) {
  return std::isfinite(d.score) && d.center_px.allFinite() && d.box_px.allFinite();
}

// Current minus previous corner positions: the velocity measurement (-tracking_hp).
CornerArray cornerVelocity(const Detection& d) {
  CornerArray v;
  for (int i = 0; i < kNumCorners; ++i) v[i] = -d.tracking_hp_px[i];
  return v;
}

// The detection with its corners relabelled as the same box turned
// quarter_turns quarters about up (2: front <-> back), every per-corner field
// alike; an odd number swaps the x and z dimensions.
Detection turnedAboutUp(const Detection& d, int quarter_turns) {
  Detection r = d;
  for (int i = 0; i < kNumCorners; ++i) {
    const int j = turnAboutUpCorner(i, quarter_turns);
    r.corner_disp_px[i] = d.corner_disp_px[j];
    r.corner_disp_sigma_px[i] = d.corner_disp_sigma_px[j];
    r.corner_hm_px[i] = d.corner_hm_px[j];
    r.corner_hm_sigma_px[i] = d.corner_hm_sigma_px[j];
    r.corner_hm_score[i] = d.corner_hm_score[j];
    r.corner_hm_valid[i] = d.corner_hm_valid[j];
    r.corner_px[i] = d.corner_px[j];
    r.corner_sigma_px[i] = d.corner_sigma_px[j];
    r.tracking_hp_px[i] = d.tracking_hp_px[j];
  }
  if (quarter_turns % 2 == 1) {
    std::swap(r.dimensions_rel.x(), r.dimensions_rel.z());
    std::swap(r.dimensions_sigma.x(), r.dimensions_sigma.z());
  }
  return r;
}

// Sum of squared distances between finite corner pairs, over `expected`, with
// the corners relabelled by quarter_turns about up.
double labellingCost(const CornerArray& corner_px, const CornerArray& expected_px, int quarter_turns) {
  double cost = 0.0;
  for (int i = 0; i < kNumCorners; ++i) {
    const Eigen::Vector2d& c = corner_px[turnAboutUpCorner(i, quarter_turns)];
    if (c.allFinite() && expected_px[i].allFinite()) cost += (c - expected_px[i]).squaredNorm();
  }
  return cost;
}

Eigen::Vector2d meanVelocity(const CornerKalmanFilter& kf) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  for (int i = 0; i < kNumCorners; ++i) {
    const Eigen::Vector2d v = kf.velocity(i);
    if (v.allFinite()) {
      sum += v;
      ++n;
    }
  }
  return n > 0 ? Eigen::Vector2d(sum / n) : Eigen::Vector2d::Zero();
}

}  // namespace

Tracker::Tracker(const CoreParams& params)
    : input_px_params_(params), params_(inImagePx(params, 1.0)), pnp_(params_) {}

void Tracker::usePixelScale(const Letterbox& letterbox) {
  const double scale = 1.0 / letterbox.inputPerImagePx();
  if (scale == image_px_per_input_px_) return;
  reset();
  image_px_per_input_px_ = scale;
  params_ = inImagePx(input_px_params_, scale);
  pnp_ = CuboidPnP(params_);
}

void Tracker::reset() {
  tracks_.clear();
  filters_.clear();
}

const std::vector<Track>& Tracker::step(const std::vector<Detection>& detections, const CameraIntrinsics& camera,
                                        const Letterbox& letterbox) {
  usePixelScale(letterbox);
  // SPEC 4.3: associate with the tracks' previous-frame state.
  gates_.clear();
  for (size_t t = 0; t < tracks_.size(); ++t)
    gates_.push_back(associationTrack(tracks_[t], filters_[t].center_velocity_px));
  const AssociationResult result = associate(gates_, detections, params_.association);

  // SPEC 4.4: matched tracks predict + update, unmatched ones predict only.
  for (const auto& match : result.matches)
    updateMatched(tracks_[match.first], filters_[match.first], detections[match.second]);
  for (int t : result.unmatched_tracks) coast(tracks_[t], filters_[t]);

  // Tracks unmatched for more than max_age frames die.
  size_t kept = 0;
  for (size_t t = 0; t < tracks_.size(); ++t) {
    if (tracks_[t].consecutive_misses > params_.max_age) continue;
    if (kept != t) {
      tracks_[kept] = tracks_[t];
      filters_[kept] = filters_[t];
    }
    ++kept;
  }
  tracks_.resize(kept);
  filters_.resize(kept);

  // SPEC 4.5-4.8 for the live tracks; births (refreshed in birth()) after them.
  const size_t num_old = tracks_.size();
  for (size_t t = 0; t < num_old; ++t) refresh(tracks_[t], filters_[t], camera);
  for (int d : result.unmatched_detections) {
    const Detection& detection = detections[d];
    if (finiteDetection(detection) && detection.score > params_.new_thresh) birth(detection, camera);
  }
  return tracks_;
}

void Tracker::updateMatched(Track& track, TrackFilters& filters, const Detection& matched) {
  filters.corners.predict();
  // Not in the paper: a detection whose corners match the track better after a
  // half turn about up (front and back confused, the same box in space) or a
  // quarter turn (labels that follow the view) is relabelled first; fusing it as
  // it is would average each corner with another one and shrink the box.
  CornerArray expected_px = track.corner_px;
  if (params_.use_kalman_filter)
    for (int i = 0; i < kNumCorners; ++i) expected_px[i] = filters.corners.position(i);
  int turns = 0;
  double best_cost = labellingCost(matched.corner_px, expected_px, 0);
  for (int k = 1; k < 4; ++k) {
    if (!(k == 2 ? params_.relabel_half_turn : params_.relabel_quarter_turn)) continue;
    const double cost = labellingCost(matched.corner_px, expected_px, k);
    if (cost < best_cost) {
      best_cost = cost;
      turns = k;
    }
  }
  filters.half_turns_in_a_row = turns == 2 ? filters.half_turns_in_a_row + 1 : 0;
  if (turns == 2 && params_.half_turn_track_after > 0 &&
      filters.half_turns_in_a_row >= params_.half_turn_track_after) {
    // The detections agree with each other against the track: the track's birth
    // had front and back swapped. Turn the track and take the detection as it is.
    turnHalfAboutUp(track, filters);
    filters.half_turns_in_a_row = 0;
    turns = 0;
  }
  Detection relabelled;  // copied only when needed: this runs per match and frame
  if (turns != 0) relabelled = turnedAboutUp(matched, turns);
  const Detection& detection = turns != 0 ? relabelled : matched;
  const CornerArray velocity = cornerVelocity(detection);
  const CornerArray* velocity_px = detection.has_tracking ? &velocity : nullptr;
  filters.corners.update(detection.corner_px, detection.corner_sigma_px, velocity_px);
  filters.dimensions.update(detection.dimensions_rel, detection.dimensions_sigma);
  filters.last_dimensions_rel = detection.dimensions_rel;
  if (!params_.use_kalman_filter) {  // "w/o filtering": the detection as it is
    track.corner_px = detection.corner_px;
    track.corner_sigma_px = detection.corner_sigma_px;
  }
  if (!params_.use_dimension_filter || !filters.dimensions.initialised()) {
    track.dimensions_rel = detection.dimensions_rel;
    track.dimensions_sigma = detection.dimensions_sigma;
  }
  if (params_.use_kalman_filter)
    filters.center_velocity_px = meanVelocity(filters.corners);
  else if (detection.has_tracking && detection.tracking_px.allFinite())
    filters.center_velocity_px = -detection.tracking_px;
  else
    filters.center_velocity_px.setZero();
  if (std::isfinite(detection.score)) track.score = detection.score;
  track.center_px = detection.center_px;  // finite: the association cost was
  track.box_px = detection.box_px;
  track.age += 1;
  track.hits += 1;
  track.consecutive_misses = 0;
  track.state = track.hits >= params_.confirm_hits ? TrackState::kConfirmed : TrackState::kTentative;
}

// The same box labelled after a half turn about its up axis: corner i takes
// corner halfTurnAboutUpCorner(i)'s place. The dimensions do not change, and the
// pose's covariance (rotation about the camera axes) neither.
void Tracker::turnHalfAboutUp(Track& track, TrackFilters& filters) {
  filters.corners.halfTurnAboutUp();
  const auto corner_px = track.corner_px;
  const auto corner_sigma_px = track.corner_sigma_px;
  const auto corner_confidence = track.corner_confidence;
  for (int i = 0; i < kNumCorners; ++i) {
    const int j = halfTurnAboutUpCorner(i);
    track.corner_px[i] = corner_px[j];
    track.corner_sigma_px[i] = corner_sigma_px[j];
    track.corner_confidence[i] = corner_confidence[j];
  }
  track.pose.T_camera_object.rotate(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()));
}

void Tracker::coast(Track& track, TrackFilters& filters) {
  filters.corners.predict();
  if (params_.use_kalman_filter) filters.center_velocity_px = meanVelocity(filters.corners);
  const Eigen::Vector2d& v = filters.center_velocity_px;
  track.center_px += v;
  track.box_px += Eigen::Vector4d(v.x(), v.y(), v.x(), v.y());
  track.age += 1;
  track.consecutive_misses += 1;
  track.state = TrackState::kCoasting;
}

void Tracker::birth(const Detection& detection, const CameraIntrinsics& camera) {
  Track track;
  track.id = next_id_++;
  track.class_id = detection.class_id;
  track.score = detection.score;
  track.state = params_.confirm_hits <= 1 ? TrackState::kConfirmed : TrackState::kTentative;
  track.age = 1;
  track.hits = 1;
  track.center_px = detection.center_px;
  track.box_px = detection.box_px;
  track.corner_px = detection.corner_px;
  track.corner_sigma_px = detection.corner_sigma_px;
  track.dimensions_rel = detection.dimensions_rel;
  track.dimensions_sigma = detection.dimensions_sigma;

  TrackFilters filters{CornerKalmanFilter(params_.process_noise_px2, params_.velocity_variance_px2), {}, {0, 0}};
  const CornerArray velocity = cornerVelocity(detection);
  filters.corners.initialise(detection.corner_px, detection.corner_sigma_px,
                             detection.has_tracking ? &velocity : nullptr);
  filters.dimensions.update(detection.dimensions_rel, detection.dimensions_sigma);
  if (params_.use_kalman_filter)
    filters.center_velocity_px = meanVelocity(filters.corners);
  else if (detection.has_tracking && detection.tracking_px.allFinite())
    filters.center_velocity_px = -detection.tracking_px;
  tracks_.push_back(track);
  filters_.push_back(filters);
  refresh(tracks_.back(), filters_.back(), camera);
}

void Tracker::initialise(const std::vector<TrackInit>& inits, const CameraIntrinsics& camera,
                         const Letterbox& letterbox) {
  usePixelScale(letterbox);
  reset();
  for (const TrackInit& init : inits) {
    Keypoints2d keypoints_px;
    projectCuboid(camera, init.T_camera_object, init.dimensions_rel, &keypoints_px);
    Track track;
    track.id = next_id_++;
    track.class_id = init.class_id;
    track.score = init.score;
    track.state = TrackState::kConfirmed;
    track.age = 1;
    track.hits = 1;
    Eigen::Vector2d lo = keypoints_px[1], hi = keypoints_px[1];
    for (int i = 0; i < kNumCorners; ++i) {
      track.corner_px[i] = keypoints_px[i + 1];
      track.corner_sigma_px[i] = Eigen::Vector2d::Constant(init.corner_sigma_px);
      lo = lo.cwiseMin(keypoints_px[i + 1]);
      hi = hi.cwiseMax(keypoints_px[i + 1]);
    }
    // The 2D box as the decoder sees it: the corners' box clipped to the image.
    const Eigen::Vector2d image_max(camera.width - 1, camera.height - 1);
    lo = lo.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(image_max);
    hi = hi.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(image_max);
    track.box_px << lo.x(), lo.y(), hi.x(), hi.y();
    track.center_px = 0.5 * (lo + hi);
    track.dimensions_rel = init.dimensions_rel;
    track.dimensions_sigma = init.dimensions_sigma;
    track.pose.valid = init.T_camera_object.translation().z() > 0.0;
    track.pose.T_camera_object = init.T_camera_object;

    TrackFilters filters{CornerKalmanFilter(params_.process_noise_px2, params_.velocity_variance_px2), {}, {0, 0}};
    filters.corners.initialise(track.corner_px, track.corner_sigma_px);
    filters.dimensions.update(init.dimensions_rel, init.dimensions_sigma);
    tracks_.push_back(track);
    filters_.push_back(filters);
    refresh(tracks_.back(), filters_.back(), camera);  // warm-started from the given pose
  }
}

void Tracker::refresh(Track& track, TrackFilters& filters, const CameraIntrinsics& camera) {
  const CoreParams& p = params_;
  // SPEC 4.5 / 4.7: filtered corners and their confidence.
  double sum_k = 0.0, sum_sigma_px = 0.0;
  for (int i = 0; i < kNumCorners; ++i) {
    double sigma_px;
    if (p.use_kalman_filter) {
      track.corner_px[i] = filters.corners.position(i);
      track.corner_sigma_px[i] = filters.corners.positionSigma(i);
      sigma_px = filters.corners.sigma(i);
    } else {
      sigma_px = track.corner_sigma_px[i].norm();
      if (!track.corner_px[i].allFinite()) sigma_px = std::numeric_limits<double>::infinity();
    }
    track.corner_confidence[i] = cornerConfidence(sigma_px, p.confidence_a, p.confidence_b, p.confidence_c);
    sum_k += track.corner_confidence[i];
    sum_sigma_px += sigma_px;
  }
  // SPEC 4.6: fused dimensions (the last detection's when the filter is off).
  if (p.use_dimension_filter && filters.dimensions.initialised()) {
    track.dimensions_rel = filters.dimensions.dimensions(track.dimensions_rel);
    track.dimensions_sigma = filters.dimensions.sigma();
  }

  // SPEC 4.7 / 4.8: PnP on the confident corners, warm-started from the last pose.
  // Not in the paper: up to its confirming frame (confirm_hits), a track
  // matched this frame to a detection that scores at least output_min_score is
  // vouched for by it while its fused corner std is still above the gate (the
  // first views of a network whose corner stds are honest but large), if that
  // std is within twice the confidence's zero point (a): solved on all its
  // finite corners, weighted by their std, and out, as frame by frame would put
  // that detection out. After that, such a detection keeps a track that was
  // out in the previous frame out (no gap of a few frames between the first
  // views and the fused corners' confidence passing the gate); a track that
  // is not out needs its corners' confidence alone.
  const double mean_k = sum_k / kNumCorners;
  const bool was_out = track.output;  // the previous frame's, set below
  const bool vouched = mean_k <= p.output_min_mean_confidence && track.consecutive_misses == 0 &&
                       (track.hits <= p.confirm_hits || was_out) && track.score >= p.output_min_score &&
                       sum_sigma_px / kNumCorners <= 2.0 * p.confidence_a;
  CornerMask use;
  for (int i = 0; i < kNumCorners; ++i)
    use[i] = vouched ? track.corner_px[i].allFinite() : track.corner_confidence[i] >= p.pnp_min_confidence;
  const CuboidPose previous = track.pose;
  track.pose = pnp_.solve(track.corner_px, track.corner_sigma_px, use, track.dimensions_rel, camera,
                          previous.valid ? &previous : nullptr);
  // Not in the paper: with labels that follow the view, a slow turn moves the
  // detections' corner labels a corner at a time, each frame too little for a
  // relabel, and the filtered corners end a quarter turn from the fused width
  // and depth, which then fit them several times worse than swapped (frames
  // on end at the fused history's weight). Then the history is swapped, when
  // the detection's own width and depth say so too and both have held for a
  // few frames in a row: one frame's odd corners are not a turn.
  CuboidPose turned;
  const bool turn_fits = track.pose.valid && p.relabel_quarter_turn &&
                         track.pose.reprojection_error_px > p.pnp_retry_rms_px && p.use_dimension_filter &&
                         filters.dimensions.initialised() && track.consecutive_misses == 0 &&
                         widthAndDepthFitSwapped(track, filters, use, camera, &turned);
  filters.swap_fits_better_in_a_row = turn_fits ? filters.swap_fits_better_in_a_row + 1 : 0;
  if (filters.swap_fits_better_in_a_row >= kQuarterTurnFrames) {
    filters.swap_fits_better_in_a_row = 0;
    filters.dimensions.swapWidthAndDepth();
    track.dimensions_rel = filters.dimensions.dimensions(track.dimensions_rel);
    track.dimensions_sigma = filters.dimensions.sigma();
    track.pose = turned;
  }
  // Not in the paper: width and depth refined with the pose from the corners,
  // the filtered dimensions as the prior (the filter keeps its own estimate).
  if (track.pose.valid && p.pnp_refine_dimensions)
    pnp_.refineDimensions(track.corner_px, track.corner_sigma_px, use, camera, &track.pose, &track.dimensions_rel,
                          &track.dimensions_sigma);

  track.confidence = boxConfidence(confidenceInputs(track.score, track.dimensions_rel, track.dimensions_sigma,
                                                    track.pose, track.box_px, track.hits),
                                   p.confidence);

  // Not held back until confirmed: a first detection with confident corners is
  // out at once (its message says TENTATIVE). Holding it to confirm_hits cost
  // 0.004 AP on the 48 held-out scenes (0.722 -> 0.718), one box per track.
  track.output = track.pose.valid && (mean_k > p.output_min_mean_confidence || vouched);

  // Reprojected keypoints (what the prior renderer draws); without a pose, the
  // filtered corners and the box centre.
  bool reprojected = false;
  if (track.pose.valid)
    reprojected = projectCuboid(camera, track.pose.T_camera_object, track.dimensions_rel, &track.reprojected_px);
  if (!reprojected) {
    track.reprojected_px[0] = track.center_px;
    for (int i = 0; i < kNumCorners; ++i) track.reprojected_px[i + 1] = track.corner_px[i];
  }
}

bool Tracker::widthAndDepthFitSwapped(const Track& track, const TrackFilters& filters, const CornerMask& use,
                                      const CameraIntrinsics& camera, CuboidPose* turned) const {
  const Eigen::Vector3d& h = track.dimensions_rel;
  const Eigen::Vector3d& d = filters.last_dimensions_rel;
  // Log-ratio distances of the detection's width and depth from the history's, as it is and swapped.
  const double as_is = std::abs(std::log(d.x() / h.x())) + std::abs(std::log(d.z() / h.z()));
  const double swapped = std::abs(std::log(d.x() / h.z())) + std::abs(std::log(d.z() / h.x()));
  if (!(swapped < as_is)) return false;  // first: the PnP below only when the detection agrees
  *turned = pnp_.solve(track.corner_px, track.corner_sigma_px, use, Eigen::Vector3d(h.z(), h.y(), h.x()), camera);
  return turned->valid && turned->reprojection_error_px < kQuarterTurnFitRatio * track.pose.reprojection_error_px;
}

CuboidPose solveDetection(const Detection& detection, const CameraIntrinsics& camera, const Letterbox& letterbox,
                          const CoreParams& input_px_params, Eigen::Vector3d* dimensions_rel,
                          Eigen::Vector3d* dimensions_sigma) {
  CornerMask use;
  use.fill(true);
  const CoreParams params = inImagePx(input_px_params, 1.0 / letterbox.inputPerImagePx());
  const CuboidPnP pnp(params);
  CuboidPose pose = pnp.solve(detection.corner_px, detection.corner_sigma_px, use, detection.dimensions_rel, camera);
  Eigen::Vector3d dims = detection.dimensions_rel, sigma = detection.dimensions_sigma;
  if (pose.valid && params.pnp_refine_dimensions)
    pnp.refineDimensions(detection.corner_px, detection.corner_sigma_px, use, camera, &pose, &dims, &sigma);
  if (dimensions_rel) *dimensions_rel = dims;
  if (dimensions_sigma) *dimensions_sigma = sigma;
  return pose;
}

}  // namespace centerpose_track
