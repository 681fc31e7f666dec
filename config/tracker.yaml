# centerpose_track TrackerNodelet parameters. Every value here is the default.
# (Loaded with subst_value, so $(find centerpose_track) works in paths.)
# Units are in brackets; "up to scale" = in units of the object's height.

# --- Input ---------------------------------------------------------------
# image_transport transport for the input image (raw, compressed, ...).
image_transport: raw
# true: the image is rectified; intrinsics come from CameraInfo P and no
# distortion is applied. false: K and D (plumb_bob / rational_polynomial).
input_is_rectified: false
# Frames that may wait while the network runs. 1: only the newest waits, so the
# output is never stale on a live camera; a larger value answers every frame of
# a replay that the node cannot keep up with, later (the oldest is dropped when
# full).
queue_size: 1
# Reset every track when an image stamp is older than the previous one
# (rosbag play --loop, a restarted camera driver). One info message per jump.
reset_on_time_jump: true

# --- Outputs -------------------------------------------------------------
# Broadcast one tf frame per output track, child "<tf_prefix><class>_<id>",
# parent = the image's frame_id. While true the tracker runs even when nobody
# subscribes to a topic (tf has no subscriber count).
publish_tf: true
# Prefix of the tracks' tf frames (e.g. "cpt/").
tf_prefix: ""
# Fixed frame (e.g. "world", "map") to publish the poses in as well, on
# ~cuboids_output_frame, via a tf lookup at the image stamp. "" = off.
output_frame: ""
# How long that tf lookup may wait [s]. A missing transform skips the
# ~cuboids_output_frame message with a warning (at most one per 5 s).
tf_timeout: 0.05
# Metric poses from the plane the objects stand on: a tf frame whose z = 0
# plane (normal +z) is their support, e.g. "base_footprint" for the floor of a
# robot, or a table's frame (a static transform). At each image stamp the node
# looks it up in the camera frame (tf_timeout) and scales each box so that its
# lowest face lies on the plane, filtered per track (scale_std_m); the message
# says scale_source SUPPORT_PLANE. Where it gives no scale (no tf, a box's
# bottom above the horizon, the plane seen edge-on) a track keeps its last
# scale, else object_height_m is used, else the pose stays up to scale (one
# warning per 5 s). "" = off.
support_frame: ""
# Height of the support plane in support_frame [m] (a table top 0.75 m above
# base_footprint: support_frame base_footprint, support_offset_m 0.75).
support_offset_m: 0.0
# Camera rays to a box's bottom corners closer to the plane than this give no
# scale (the plane seen edge-on: a small angle error is a large depth error) [deg].
support_min_angle_deg: 3.0
# Lifetime of the rviz markers [s]; 0 = until replaced.
marker_lifetime: 0.5
# Feed the previous frame's rendered tracks to the network (CenterPoseTrack's
# prior heatmaps, SPEC 5). false = frame-by-frame network, tracking still on.
use_prior_heatmaps: true
# Test-time flip (not in the paper; models/box_synthetic.md has the numbers):
# "alternate" runs every other frame mirrored (its heads mapped back), so the
# Kalman and dimension filters average both views at no extra cost; "average"
# runs both every frame and averages the heads (the best boxes, twice the
# network time); "off" runs the network once, as trained.
flip_test: alternate
# With a model that has a front graph (docs/model_description.md): the heads
# other than the heatmaps only at the cells the decoder reads. The same tracks
# as the whole graph, in less network time; false runs the whole graph.
sparse_heads: true

# --- Category --------------------------------------------------------------
# Which section of `categories` to use. The launch args `model` and
# `model_description` override that section's files.
category: box
categories:
  box:
    # ONNX model and its description file (docs/model_description.md).
    model: $(find centerpose_track)/models/box.onnx
    model_description: $(find centerpose_track)/models/box.yaml
    # Name in messages, markers and tf frames ("" = the category name).
    class_name: box
    # Real height of the tracked objects [m]: turns the up-to-scale pose into
    # metres (translation, covariance, metric_dimensions; is_metric true).
    # 0 = publish up to scale (is_metric false).
    object_height_m: 0.0
    # Per-category thresholds; any key of `core` below may be set here.
    vis_thresh: 0.3
    new_thresh: 0.3

# --- Tracking core (SPEC sections 2, 4, 5); every key is optional ----------
# One pixel unit: every pixel constant below is in NETWORK-INPUT pixels
# ("input px": the pixels of the 256 px letterboxed image the network sees),
# so that a scene gives the same tracks at any camera resolution; the node
# converts them to image pixels once per image size. Head-map constants are in
# head cells (4 input px). The defaults were tuned on 320 x 240 frames (0.8
# input px per image px): SPEC's a = 9, b = 3 image px there are 7.2, 2.4 here.
core:
  # Decoder (SPEC 2)
  max_detections: 100          # centre peaks kept after NMS (K)
  vis_thresh: 0.3              # detections kept above this score [0..1]
  hm_hp_thresh: 0.1            # heatmap corner valid above this score [0..1]
  hm_hp_window: 11             # window for heatmap-corner moments [cells]
  hm_corner_max_dist: 0.5      # heatmap corner within this x max(w, h) of the displacement corner
  box_nms_iou: 0.5             # soft-NMS IoU threshold on 2D boxes
  soft_nms_sigma: 0.5          # Gaussian soft-NMS sigma
  default_disp_sigma_cells: 1.0  # displacement-corner std without an uncertainty head [cells]
  default_scale_sigma: 0.1     # relative-dimension std without an uncertainty head
  # Tracker (SPEC 4)
  association: greedy          # greedy (score order) or hungarian
  use_kalman_filter: true      # Kalman filter on the corners (SPEC 4.5)
  use_dimension_filter: true   # Bayesian filter on the dimensions (SPEC 4.6)
  relabel_half_turn: true      # a detection with front and back swapped against its track is relabelled before the update
  # The next two follow the model's corner labels unless set here: annotated
  # labels false and 3, canonical labels (models/box.yaml) true and 0.
  # relabel_quarter_turn: false  # ... and one a quarter turn about up from it (x and z swapped); also a
  #                              # track whose corners (and detections) fit its width and depth swapped swaps them
  # half_turn_track_after: 3     # ... but after that many in a row the track is turned instead (0: never)
  new_thresh: 0.3              # a detection starts a track above this score
  max_age: 5                   # frames a track coasts unmatched before it dies
  confirm_hits: 2              # matched frames before a track is CONFIRMED (before, a track with confident corners is published as TENTATIVE)
  velocity_variance_px2: 12.8  # R of the corner velocity measurement [input px^2]
  # Those marked (*) take the model description's tuned value unless set
  # here (docs/model_description.md; models/box.yaml carries process_noise_px2
  # and output_min_score); the defaults shown are the tracker's own.
  # process_noise_px2: 0.032   # (*) Kalman process noise Q (position, velocity) [input px^2]; lower = smoother for a static scene and steady camera, higher = follows a fast camera
  # confidence_a: 7.2          # (*) corner confidence k(sigma) (SPEC 4.7): k = 0 at a [input px]
  # confidence_b: 2.4          # (*)   k = 1 - c at b [input px] (set both or neither)
  confidence_c: 0.15
  # pnp_min_confidence: 0.15   # (*) corners below this k are left out of PnP
  # output_min_mean_confidence: 0.25  # (*) a track is published only above this mean k
  # output_min_score: 1.01     # (*) ... or, up to confirm_hits or while out the frame before, while matched to a detection scoring at least this, its mean corner std within 2 x confidence_a (above 1: never)
  # The published confidence (ranks the boxes; not in the paper), a logistic model:
  # logit(c) = w_score logit(score) + w_shape log(shape std / value) + w_fit log(PnP error / box
  # diagonal) + w_hits log(matched frames) + bias, fitted by scripts/fit_confidence.py on tuning
  # scenes (models/box_synthetic.md). w_score 1 and the others 0: the detection score alone.
  # The model description's confidence_weights (fitted for that network) apply
  # unless one of these is set; without either, the first model's fit below.
  # confidence_w_score: 0.553
  # confidence_w_shape: -2.602
  # confidence_w_fit: -1.155
  # confidence_w_hits: -1.029
  # confidence_bias: -7.602
  # PnP (SPEC 3)
  pnp_min_corners: 4           # fewer valid corners: no pose
  pnp_epnp_below: 6            # EPnP start below this many corners
  pnp_retry_rms_px: 1.6        # a PnP fit worse than max(this, 3 x the corners' std) tries other starts [input px]
  pnp_refine_dimensions: false  # estimate width and depth with the pose from the corners (prior: the dimension filter); helps only with cuboid-consistent corners
  # Prior heatmaps (SPEC 5)
  prior_min_score: 0.1         # tracks drawn into the prior at or above this score
  prior_min_overlap: 0.7       # CornerNet radius overlap of the blobs
  prior_at_filtered_corners: true  # corner blobs at the Kalman-filtered corners; false: reprojected from the pose (SPEC 5), which feeds drifted dimensions back
  # prior_corner_peak_scale: 1.0  # (*) corner blob peak = this x the corner's confidence k (1: SPEC 5); lower: the network reads the corners more from the image, less from its prior
  prior_every_n_frames: 1      # the prior into the network on one frame in n, zeros between (1: every frame, the paper; 2 scores higher on renders with the shipped model, lower mean IoU on the real cube: params.h)
