<!-- Replays a bag (e.g. data/demo/demo.bag from scripts/make_demo_bag.sh) on
     simulated time through the tracker, with rviz if asked for. -->
<launch>
  <arg name="bag" default="$(find centerpose_track)/data/demo/demo.bag"/>
  <!-- Playback speed factor, and whether to loop (the tracker resets on each loop). -->
  <arg name="rate" default="1.0"/>
  <arg name="loop" default="false"/>
  <!-- Seconds to wait before playing, so that the tracker is subscribed. -->
  <arg name="delay" default="3.0"/>
  <arg name="camera" default="/camera"/>
  <arg name="config" default="$(find centerpose_track)/config/tracker.yaml"/>
  <arg name="model" default=""/>
  <arg name="model_description" default=""/>
  <arg name="output_frame" default=""/>
  <!-- The demo bag's world frame has the floor at z = 0: support_frame:=world gives metric poses. -->
  <arg name="support_frame" default=""/>
  <arg name="rviz" default="false"/>
  <arg name="fixed_frame" default="world"/>
  <arg name="rviz_config" default="$(find centerpose_track)/config/centerpose_track.rviz"/>

  <arg name="loop_flag" value="$(eval '-l' if loop else '')"/>
  <!-- true: the bag has $(arg camera)/image_raw/compressed only (scripts/make_demo_bag.sh). -->
  <arg name="compressed" default="true"/>
  <param name="use_sim_time" value="true"/>
  <node pkg="rosbag" type="play" name="player" output="screen"
        args="--clock -d $(arg delay) -r $(arg rate) $(arg loop_flag) $(arg bag)"/>

  <!-- The demo bag stores JPEG (image_raw/compressed): decode it in the tracker's manager. -->
  <include if="$(arg compressed)" file="$(find centerpose_track)/launch/decompress.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="manager" value="centerpose_tracker_manager"/>
  </include>
  <include file="$(find centerpose_track)/launch/tracker.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="model_description" value="$(arg model_description)"/>
    <arg name="output_frame" value="$(arg output_frame)"/>
    <arg name="support_frame" value="$(arg support_frame)"/>
  </include>

  <include if="$(arg rviz)" file="$(find centerpose_track)/launch/rviz.launch">
    <arg name="fixed_frame" value="$(arg fixed_frame)"/>
    <arg name="config" value="$(arg rviz_config)"/>
  </include>
</launch>
