// Association (SPEC 4.3): the cost of a track-detection pair and the greedy
// and Hungarian assignments, against closed forms and brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <vector>

#include "centerpose_track/core/association.h"

using namespace centerpose_track;


TEST(AssociationTest, CostIsSquaredDistanceOfBackProjectedCentre) {
  AssociationTrack track;
  track.center_px = Eigen::Vector2d(100, 100);
  track.box_area_px2 = 400;
  Detection d;
  d.center_px = Eigen::Vector2d(110, 95);
  d.box_px << 90, 80, 130, 110;  // area 1200
  d.has_tracking = true;
  d.tracking_px = Eigen::Vector2d(-7, 1);  // previous = (103, 96)
  EXPECT_NEAR(associationCost(track, d), 9.0 + 16.0, 1e-12);
  // Beyond the track's box area (400) even though inside the detection's.
  d.tracking_px = Eigen::Vector2d(15, 0);  // previous = (125, 95): cost 650
  EXPECT_EQ(associationCost(track, d), kInvalidAssociationCost);
  track.box_area_px2 = 1e6;
  EXPECT_NEAR(associationCost(track, d), 650.0, 1e-12);
  // Beyond the detection's box area.
  d.box_px << 100, 100, 120, 120;  // area 400
  EXPECT_EQ(associationCost(track, d), kInvalidAssociationCost);
}

TEST(AssociationTest, ClassesMustAgreeAndNaNIsInvalid) {
  AssociationTrack track;
  track.center_px = Eigen::Vector2d(50, 50);
  track.box_area_px2 = 1e4;
  Detection d;
  d.center_px = Eigen::Vector2d(52, 50);
  d.box_px << 0, 0, 100, 100;
  EXPECT_NEAR(associationCost(track, d), 4.0, 1e-12);
  d.class_id = 1;
  EXPECT_EQ(associationCost(track, d), kInvalidAssociationCost);
  d.class_id = 0;
  d.center_px.x() = std::nan("");
  EXPECT_EQ(associationCost(track, d), kInvalidAssociationCost);
}

TEST(AssociationTest, WithoutTrackingHeadsComparesWithTheTracksMotion) {
  AssociationTrack track;
  track.center_px = Eigen::Vector2d(50, 50);
  track.velocity_px = Eigen::Vector2d(5, 0);
  track.box_area_px2 = 1e4;
  Detection d;
  d.center_px = Eigen::Vector2d(56, 50);
  d.box_px << 0, 0, 100, 100;
  EXPECT_NEAR(associationCost(track, d), 1.0, 1e-12);
}

TEST(AssociationTest, GreedyServesDetectionsInScoreOrder) {
  // Detection 1 (higher score) takes track 0 although detection 0 is nearer.
  Eigen::MatrixXd cost(2, 2);
  cost << 1.0, 4.0,  //
      kInvalidAssociationCost, 9.0;
  const AssociationResult r = greedyAssignment(cost, {0.5, 0.9});
  ASSERT_EQ(r.matches.size(), 1u);
  EXPECT_EQ(r.matches[0], std::make_pair(0, 1));
  EXPECT_EQ(r.unmatched_tracks, std::vector<int>{1});
  EXPECT_EQ(r.unmatched_detections, std::vector<int>{0});
  // Hungarian matches both: (0, 0) and (1, 1).
  const AssociationResult h = hungarianAssignment(cost);
  ASSERT_EQ(h.matches.size(), 2u);
  EXPECT_TRUE(h.unmatched_tracks.empty() && h.unmatched_detections.empty());
}

TEST(AssociationTest, HungarianEqualsBruteForceOnRandomMatrices) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> value(0.0, 10.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 6, cols = 1 + (trial / 6) % 6;
    Eigen::MatrixXd cost(rows, cols);
    for (int i = 0; i < cost.size(); ++i) cost.data()[i] = value(rng);
    const std::vector<int> assignment = hungarian(cost);
    ASSERT_EQ(int(assignment.size()), rows);
    double total = 0.0;
    std::set<int> cols_used;
    int assigned = 0;
    for (int r = 0; r < rows; ++r) {
      if (assignment[r] < 0) continue;
      total += cost(r, assignment[r]);
      cols_used.insert(assignment[r]);
      ++assigned;
    }
    ASSERT_EQ(int(cols_used.size()), assigned);  // injective
    ASSERT_EQ(assigned, std::min(rows, cols));
    // Brute force over the permutations of the longer side.
    const bool transpose = rows > cols;
    const Eigen::MatrixXd c = transpose ? Eigen::MatrixXd(cost.transpose()) : cost;
    std::vector<int> perm(c.cols());
    std::iota(perm.begin(), perm.end(), 0);
    double best = std::numeric_limits<double>::infinity();
    do {
      double sum = 0.0;
      for (int r = 0; r < c.rows(); ++r) sum += c(r, perm[r]);
      best = std::min(best, sum);
    } while (std::next_permutation(perm.begin(), perm.end()));
    EXPECT_NEAR(total, best, 1e-9) << rows << "x" << cols;
  }
}

TEST(AssociationTest, HungarianAssignmentMatchesMostValidPairsThenLeastCost) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> value(0.0, 10.0), u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int rows = 1 + trial % 5, cols = 1 + (trial / 5) % 5;
    Eigen::MatrixXd cost(rows, cols);
    for (int i = 0; i < cost.size(); ++i) cost.data()[i] = u(rng) < 0.4 ? kInvalidAssociationCost : value(rng);
    const AssociationResult r = hungarianAssignment(cost);
    double total = 0.0;
    for (const auto& m : r.matches) {
      ASSERT_TRUE(std::isfinite(cost(m.first, m.second)));
      total += cost(m.first, m.second);
    }
    EXPECT_EQ(r.matches.size() + r.unmatched_tracks.size(), size_t(rows));
    EXPECT_EQ(r.matches.size() + r.unmatched_detections.size(), size_t(cols));
    // Brute force over partial matchings: each row picks a column or none.
    int best_count = -1;
    double best_cost = 0.0;
    std::vector<int> pick(rows, -1);
    std::function<void(int, std::vector<bool>&, int, double)> search = [&](int row, std::vector<bool>& used, int count,
                                                                           double sum) {
      if (row == rows) {
        if (count > best_count || (count == best_count && sum < best_cost)) {
          best_count = count;
          best_cost = sum;
        }
        return;
      }
      search(row + 1, used, count, sum);
      for (int c = 0; c < cols; ++c)
        if (!used[c] && std::isfinite(cost(row, c))) {
          used[c] = true;
          search(row + 1, used, count + 1, sum + cost(row, c));
          used[c] = false;
        }
    };
    std::vector<bool> used(cols, false);
    search(0, used, 0, 0.0);
    EXPECT_EQ(int(r.matches.size()), best_count);
    EXPECT_NEAR(total, best_cost, 1e-9);
  }
}
