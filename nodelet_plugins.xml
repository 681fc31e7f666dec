<library path="lib/libcenterpose_track_nodelet">
  <class name="centerpose_track/TrackerNodelet" type="centerpose_track::TrackerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>
      Detects and tracks cuboid objects of one category in an image stream and
      publishes their 6-DoF poses, dimensions, track ids and tf frames.
    </description>
  </class>
</library>
