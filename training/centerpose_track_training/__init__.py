"""Training side of centerpose_track: the CenterPoseTrack network (paper Fig. 2,
SPEC section 1), its data, targets, losses, training loop and ONNX export."""
