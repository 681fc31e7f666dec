<!-- Decodes $(arg camera)/image_raw/compressed (sensor_msgs/CompressedImage, JPEG or
     PNG, as in the demo bag) into $(arg camera)/image_raw (bgr8) with the
     DecompressNodelet: loaded into an existing nodelet manager, into one of its
     own, or standalone. Subscribes only while image_raw has subscribers. -->
<launch>
  <!-- Camera namespace: reads $(arg camera)/image_raw/compressed, writes $(arg camera)/image_raw. -->
  <arg name="camera" default="camera"/>
  <arg name="name" default="image_decompress"/>
  <!-- Existing nodelet manager to load into (e.g. centerpose_tracker_manager); empty = start our own. -->
  <arg name="manager" default=""/>
  <!-- true: run as a standalone nodelet process (manager ignored). -->
  <arg name="standalone" default="false"/>
  <arg name="queue_size" default="5"/>

  <arg name="own_manager" value="$(eval manager == '' and not standalone)"/>
  <arg name="manager_name" value="$(arg name)_manager" if="$(eval manager == '')"/>
  <arg name="manager_name" value="$(arg manager)" unless="$(eval manager == '')"/>

  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="$(arg manager_name)"
        args="manager" output="screen"/>

  <node pkg="nodelet" type="nodelet" name="$(arg name)" output="screen"
        args="$(eval ('standalone' if standalone else 'load') + ' centerpose_track/DecompressNodelet' + ('' if standalone else ' ' + manager_name))">
    <param name="queue_size" value="$(arg queue_size)"/>
    <remap from="in/compressed" to="$(arg camera)/image_raw/compressed"/>
    <remap from="out" to="$(arg camera)/image_raw"/>
  </node>
</launch>
