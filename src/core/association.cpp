// Track-detection association (SPEC 4.3): validity-gated squared centre
// distance, greedy in score order or a small Kuhn-Munkres.
#include "centerpose_track/core/association.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace centerpose_track {

namespace {
double boxArea(const Eigen::Vector4d& box_px) {
  return std::max(box_px[2] - box_px[0], 0.0) * std::max(box_px[3] - box_px[1], 0.0);
}

AssociationResult fromAssignment(const Eigen::MatrixXd& cost, const std::vector<int>& track_to_detection) {
  AssociationResult result;
  std::vector<bool> detection_matched(cost.cols(), false);
  for (int t = 0; t < cost.rows(); ++t) {
    const int d = track_to_detection[t];
    if (d >= 0 && std::isfinite(cost(t, d))) {
      result.matches.emplace_back(t, d);
      detection_matched[d] = true;
    } else {
      result.unmatched_tracks.push_back(t);
    }
  }
  for (int d = 0; d < cost.cols(); ++d)
    if (!detection_matched[d]) result.unmatched_detections.push_back(d);
  return result;
}
}  // namespace

AssociationTrack associationTrack(const Track& track, const Eigen::Vector2d& velocity_px) {
  AssociationTrack a;
  a.class_id = track.class_id;
  a.center_px = track.center_px;
  a.velocity_px = velocity_px;
  a.box_area_px2 = boxArea(track.box_px);
  return a;
}

double associationCost(const AssociationTrack& track, const Detection& detection) {
  if (track.class_id != detection.class_id) return kInvalidAssociationCost;
  Eigen::Vector2d diff;
  if (detection.has_tracking)
    diff = (detection.center_px + detection.tracking_px) - track.center_px;
  else
    diff = detection.center_px - (track.center_px + track.velocity_px);
  const double cost = diff.squaredNorm();
  // NaN fails every comparison below, so it is invalid too.
  if (!(cost <= track.box_area_px2) || !(cost <= boxArea(detection.box_px))) return kInvalidAssociationCost;
  return cost;
}

Eigen::MatrixXd associationCosts(const std::vector<AssociationTrack>& tracks,
                                 const std::vector<Detection>& detections) {
  Eigen::MatrixXd cost(tracks.size(), detections.size());
  for (size_t t = 0; t < tracks.size(); ++t)
    for (size_t d = 0; d < detections.size(); ++d) cost(t, d) = associationCost(tracks[t], detections[d]);
  return cost;
}

AssociationResult greedyAssignment(const Eigen::MatrixXd& cost, const std::vector<double>& detection_scores) {
  std::vector<int> order(cost.cols());
  std::iota(order.begin(), order.end(), 0);
  // NaN scores go last (a NaN in the comparison would break the sort).
  auto key = [&](int d) { return std::isnan(detection_scores[d]) ? -kInvalidAssociationCost : detection_scores[d]; };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) > key(b); });
  std::vector<int> track_to_detection(cost.rows(), -1);
  for (int d : order) {
    int best = -1;
    for (int t = 0; t < cost.rows(); ++t)
      if (track_to_detection[t] < 0 && std::isfinite(cost(t, d)) && (best < 0 || cost(t, d) < cost(best, d)))
        best = t;
    if (best >= 0) track_to_detection[best] = d;
  }
  return fromAssignment(cost, track_to_detection);
}

std::vector<int> hungarian(const Eigen::MatrixXd& cost) {
  const int rows = int(cost.rows()), cols = int(cost.cols());
  if (rows == 0) return {};
  if (cols == 0) return std::vector<int>(rows, -1);
  if (rows > cols) {  // solve the transpose, then invert the assignment
    const std::vector<int> col_to_row = hungarian(cost.transpose());
    std::vector<int> row_to_col(rows, -1);
    for (int c = 0; c < cols; ++c)
      if (col_to_row[c] >= 0) row_to_col[col_to_row[c]] = c;
    return row_to_col;
  }
  // Shortest augmenting paths with potentials u (rows), v (columns); 1-based,
  // column 0 is the virtual start. Each row is added in O(n m).
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(rows + 1, 0.0), v(cols + 1, 0.0), min_slack(cols + 1);
  std::vector<int> row_of_col(cols + 1, 0), prev_col(cols + 1, 0);
  std::vector<bool> used(cols + 1);
  for (int r = 1; r <= rows; ++r) {
    row_of_col[0] = r;
    int col = 0;
    std::fill(min_slack.begin(), min_slack.end(), inf);
    std::fill(used.begin(), used.end(), false);
    do {
      used[col] = true;
      const int row = row_of_col[col];
      double delta = inf;
      int next = 0;
      for (int j = 1; j <= cols; ++j) {
        if (used[j]) continue;
        const double slack = cost(row - 1, j - 1) - u[row] - v[j];
        if (slack < min_slack[j]) {
          min_slack[j] = slack;
          prev_col[j] = col;
        }
        if (min_slack[j] < delta) {
          delta = min_slack[j];
          next = j;
        }
      }
      for (int j = 0; j <= cols; ++j) {
        if (used[j]) {
          u[row_of_col[j]] += delta;
          v[j] -= delta;
        } else {
          min_slack[j] -= delta;
        }
      }
      col = next;
    } while (row_of_col[col] != 0);
    do {  // augment along the path back to the start
      const int back = prev_col[col];
      row_of_col[col] = row_of_col[back];
      col = back;
    } while (col != 0);
  }
  std::vector<int> row_to_col(rows, -1);
  for (int j = 1; j <= cols; ++j)
    if (row_of_col[j] > 0) row_to_col[row_of_col[j] - 1] = j - 1;
  return row_to_col;
}

AssociationResult hungarianAssignment(const Eigen::MatrixXd& cost) {
  // Invalid pairs cost more than every valid assignment together, so the most
  // valid pairs are matched first; they are then dropped from the result.
  double finite_sum = 0.0;
  for (int i = 0; i < cost.size(); ++i)
    if (std::isfinite(cost.data()[i])) finite_sum += std::abs(cost.data()[i]);
  const double invalid = 1.0 + 2.0 * finite_sum;
  const Eigen::MatrixXd gated = cost.unaryExpr([invalid](double c) { return std::isfinite(c) ? c : invalid; });
  return fromAssignment(cost, hungarian(gated));
}

AssociationResult associate(const std::vector<AssociationTrack>& tracks, const std::vector<Detection>& detections,
                            AssociationMethod method) {
  const Eigen::MatrixXd cost = associationCosts(tracks, detections);
  if (method == AssociationMethod::kHungarian) return hungarianAssignment(cost);
  std::vector<double> scores(detections.size());
  for (size_t d = 0; d < detections.size(); ++d) scores[d] = detections[d].score;
  return greedyAssignment(cost, scores);
}

}  // namespace centerpose_track
