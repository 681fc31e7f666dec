# centerpose_track TrackerNodelet parameters. Every value here is the default.
# (Loaded with subst_value, so $(find centerpose_track) works in paths.)

# image_transport transport for the input image (raw, compressed, ...).
image_transport: raw
