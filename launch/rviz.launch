<!-- rviz with the tracker's debug image, cuboid markers and tf frames.
     fixed_frame: the camera optical frame of the images, or a fixed frame
     (e.g. world) that /tf connects to it. -->
<launch>
  <arg name="config" default="$(find centerpose_track)/config/centerpose_track.rviz"/>
  <arg name="fixed_frame" default=""/>
  <arg name="frame_args" value="$(eval '' if fixed_frame == '' else '-f ' + fixed_frame)"/>
  <node pkg="rviz" type="rviz" name="centerpose_track_rviz" args="-d $(arg config) $(arg frame_args)"/>
</launch>
