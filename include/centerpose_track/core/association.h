// Data association of detections to tracks (SPEC 4.3, paper III-D after
// CenterTrack): cost = squared distance between the detection's centre carried
// back to the previous frame and the track's centre; greedy or Hungarian.
#pragma once

#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "centerpose_track/core/detection.h"
#include "centerpose_track/core/params.h"
#include "centerpose_track/core/track.h"

namespace centerpose_track {

// What association needs of a track.
struct AssociationTrack {
  int class_id = 0;
  Eigen::Vector2d center_px{0, 0};    // centre in the previous frame
  Eigen::Vector2d velocity_px{0, 0};  // centre motion per frame (used without tracking heads)
  double box_area_px2 = 0.0;          // area of its 2D box
};

AssociationTrack associationTrack(const Track& track, const Eigen::Vector2d& velocity_px = Eigen::Vector2d::Zero());

constexpr double kInvalidAssociationCost = std::numeric_limits<double>::infinity();

// SPEC 4.3: previous-frame centre of the detection = centre + tracking (previous
// minus current) when it has tracking heads; without them, the detection centre
// is compared with the track's centre moved by its velocity. Cost = squared
// distance; kInvalidAssociationCost if the classes differ, the cost exceeds the
// track's or the detection's 2D box area, or anything is non-finite.
double associationCost(const AssociationTrack& track, const Detection& detection);

// Rows = tracks, columns = detections.
Eigen::MatrixXd associationCosts(const std::vector<AssociationTrack>& tracks,
                                 const std::vector<Detection>& detections);

struct AssociationResult {
  std::vector<std::pair<int, int>> matches;  // (track index, detection index)
  std::vector<int> unmatched_tracks;
  std::vector<int> unmatched_detections;
};

// Detections in descending score order each take the cheapest valid free track.
AssociationResult greedyAssignment(const Eigen::MatrixXd& cost, const std::vector<double>& detection_scores);

// Minimum-cost assignment (Kuhn-Munkres, O(n^3)) of a rectangular matrix of
// finite costs: for each row the assigned column, or -1 (only when rows > cols).
std::vector<int> hungarian(const Eigen::MatrixXd& cost);

// Hungarian on the valid pairs: the most valid matches, then the least cost.
AssociationResult hungarianAssignment(const Eigen::MatrixXd& cost);

AssociationResult associate(const std::vector<AssociationTrack>& tracks, const std::vector<Detection>& detections,
                            AssociationMethod method);

}  // namespace centerpose_track
