# One tracked object of one image: its 6-DoF pose, cuboid dimensions, keypoints
# and track bookkeeping. Published inside TrackedCuboidArray.
#
# Object frame (the pose's child frame): origin at the cuboid centre, x to the
# object's right, y up (along its height), z out of its front face; the 8 corners
# are the Objectron keypoints 1..8 over (x, y, z) in {-,+}^3, lexicographic:
# 1(---) 2(--+) 3(-+-) 4(-++) 5(+--) 6(+-+) 7(++-) 8(+++).

# Image stamp; frame_id = the image's camera optical frame (REP-103:
# x right, y down, z forward).
std_msgs/Header header

# Track identity: stable over the track's life, never reused within a run.
int32 track_id
string class_name
# Detection confidence of the last matched detection, 0..1.
float32 score
# Confidence of the 3D box, 0..1: how likely it is right (3D IoU >= 0.5 on the
# tuning scenes), a logistic model of the score, the shape's relative std, the
# PnP fit and the track's matched frames (core parameters confidence_w_*;
# models/README.md). Sort or threshold by this.
float32 confidence

uint8 TENTATIVE=0   # born, not yet confirmed by enough detections
uint8 CONFIRMED=1   # matched in this frame
uint8 COASTING=2    # not matched in this frame; pose predicted by the filter
uint8 state
# Frames since the track was born, and frames since it was last matched.
uint32 age
uint32 consecutive_misses

# Pose of the object frame in header.frame_id. Position in metres when
# is_metric is true, otherwise in units of the object's height (height = 1).
# Covariance: row-major 6x6 over (x, y, z, rot_x, rot_y, rot_z), position in the
# same unit as the position (squared), rotation in rad^2 about the fixed axes of
# header.frame_id; propagated from the keypoint uncertainties through PnP.
geometry_msgs/PoseWithCovariance pose

# True if the position (and metric_dimensions) are in metres.
bool is_metric
# Metres per unit of height used to make the pose metric (0 when not metric),
# its standard deviation (0 for a known object height), and where it came from:
# SCALE_OBJECT_HEIGHT: the category's object_height_m; SCALE_SUPPORT_PLANE:
# filtered over the track's frames so that its lowest face lies on the plane of
# support_frame (the pose covariance includes the scale's std).
float64 scale_m
float64 scale_std_m
uint8 SCALE_NONE=0
uint8 SCALE_OBJECT_HEIGHT=1
uint8 SCALE_SUPPORT_PLANE=2
uint8 scale_source

# Relative cuboid dimensions (width x, height y, depth z) with height = 1, and
# their standard deviations (same unit), from the dimension filter.
geometry_msgs/Vector3 dimensions
geometry_msgs/Vector3 dimensions_std
# Dimensions in metres (dimensions * scale_m); zeros when not metric.
geometry_msgs/Vector3 metric_dimensions

# The 9 keypoints (0 = centre, 1..8 = corners, order above) in original image
# pixels (x right, y down, origin at the top-left pixel's corner), as filtered by
# the tracker (keypoint 0 is the 2D box centre), with their standard deviations
# in pixels and their confidences 0..1 (SPEC 4.7; 1 for the centre).
float32[18] keypoints_px
float32[18] keypoints_std_px
float32[9] keypoint_confidence
# The 9 keypoints reprojected from the final pose, image pixels.
float32[18] reprojected_keypoints_px
# RMS reprojection error of the PnP corners, pixels.
float32 reprojection_error_px

# 2D box of the object in image pixels: x_min, y_min, x_max, y_max.
float32[4] box_px
