<!-- Detects and tracks cuboid objects in one camera's images.
     Runs the TrackerNodelet in a nodelet manager (its own, or an existing one),
     or as the standalone tracker_node executable (the same code). -->
<launch>
  <!-- Camera namespace: the tracker reads $(arg camera)/$(arg image) and $(arg camera)/camera_info. -->
  <arg name="camera" default="camera"/>
  <arg name="image" default="image_raw"/>
  <!-- Name of the tracker node (its topics are ~cuboids, ~markers, ~debug_image). -->
  <arg name="name" default="centerpose_tracker"/>
  <!-- Existing nodelet manager to load into; empty = start our own. -->
  <arg name="manager" default=""/>
  <!-- true: run the tracker_node executable instead of a nodelet (manager ignored). -->
  <arg name="standalone" default="false"/>
  <!-- Parameter file; see its comments for every parameter. -->
  <arg name="config" default="$(find centerpose_track)/config/tracker.yaml"/>
  <!-- Override the model (ONNX) and its description file; empty = the config's. -->
  <arg name="model" default=""/>
  <arg name="model_description" default=""/>
  <!-- Category section of the config; empty = the config's `category`. -->
  <arg name="category" default=""/>
  <!-- Fixed frame for ~cuboids_output_frame; empty = the config's (off by default). -->
  <arg name="output_frame" default=""/>
  <!-- Frame whose z = 0 plane the objects stand on (metric poses); empty = the config's (off by default). -->
  <arg name="support_frame" default=""/>
  <arg name="respawn" default="false"/>
  <!-- Frames that may wait for the network (empty: the config's, 1 = newest only). -->
  <arg name="queue_size" default=""/>

  <arg name="own_manager" value="$(eval manager == '' and not standalone)"/>
  <arg name="manager_name" value="$(arg name)_manager" if="$(eval manager == '')"/>
  <arg name="manager_name" value="$(arg manager)" unless="$(eval manager == '')"/>

  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="$(arg manager_name)"
        args="manager" output="screen" respawn="$(arg respawn)"/>

  <!-- As a nodelet -->
  <node unless="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg name)" output="screen"
        args="load centerpose_track/TrackerNodelet $(arg manager_name)" respawn="$(arg respawn)">
    <rosparam command="load" file="$(arg config)" subst_value="true"/>
    <param if="$(eval model != '')" name="model" value="$(arg model)"/>
    <param if="$(eval model_description != '')" name="model_description" value="$(arg model_description)"/>
    <param if="$(eval category != '')" name="category" value="$(arg category)"/>
    <param if="$(eval output_frame != '')" name="output_frame" value="$(arg output_frame)"/>
    <param if="$(eval support_frame != '')" name="support_frame" value="$(arg support_frame)"/>
    <param if="$(eval queue_size != '')" name="queue_size" value="$(arg queue_size)"/>
    <remap from="image" to="$(arg camera)/$(arg image)"/>
  </node>

  <!-- Standalone -->
  <node if="$(arg standalone)" pkg="centerpose_track" type="tracker_node" name="$(arg name)" output="screen"
        respawn="$(arg respawn)" required="$(eval not respawn)">
    <rosparam command="load" file="$(arg config)" subst_value="true"/>
    <param if="$(eval model != '')" name="model" value="$(arg model)"/>
    <param if="$(eval model_description != '')" name="model_description" value="$(arg model_description)"/>
    <param if="$(eval category != '')" name="category" value="$(arg category)"/>
    <param if="$(eval output_frame != '')" name="output_frame" value="$(arg output_frame)"/>
    <param if="$(eval support_frame != '')" name="support_frame" value="$(arg support_frame)"/>
    <param if="$(eval queue_size != '')" name="queue_size" value="$(arg queue_size)"/>
    <remap from="image" to="$(arg camera)/$(arg image)"/>
  </node>
</launch>
