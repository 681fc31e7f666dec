<library path="lib/libcenterpose_track_nodelet">
  <class name="centerpose_track/TrackerNodelet" type="centerpose_track::TrackerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>
      Detects and tracks cuboid objects of one category in an image stream and
      publishes their 6-DoF poses, dimensions, track ids and tf frames.
    </description>
  </class>
  <class name="centerpose_track/DecompressNodelet" type="centerpose_track::DecompressNodelet"
         base_class_type="nodelet::Nodelet">
    <description>
      Decodes sensor_msgs/CompressedImage (JPEG or PNG, e.g. from the demo bag)
      on in/compressed into a bgr8 sensor_msgs/Image on out, keeping the header.
    </description>
  </class>
</library>
