<!-- Detects and tracks cuboid objects in one camera's images.
     Runs the TrackerNodelet in a nodelet manager (its own, or an existing one). -->
<launch>
  <!-- Camera namespace: the tracker reads $(arg camera)/$(arg image) and $(arg camera)/camera_info. -->
  <arg name="camera" default="camera"/>
  <arg name="image" default="image_raw"/>
  <!-- Name of the tracker node (its topics are ~cuboids, ~markers, ~debug_image). -->
  <arg name="name" default="centerpose_tracker"/>
  <!-- Existing nodelet manager to load into; empty = start our own. -->
  <arg name="manager" default=""/>
  <!-- Parameter file; see its comments for every parameter. -->
  <arg name="config" default="$(find centerpose_track)/config/tracker.yaml"/>
  <!-- Override the model (ONNX) and its description file; empty = the config's. -->
  <arg name="model" default=""/>
  <arg name="model_description" default=""/>
  <arg name="respawn" default="false"/>

  <arg name="own_manager" value="$(eval manager == '')"/>
  <arg name="manager_name" value="$(arg name)_manager" if="$(arg own_manager)"/>
  <arg name="manager_name" value="$(arg manager)" unless="$(arg own_manager)"/>

  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="$(arg manager_name)"
        args="manager" output="screen" respawn="$(arg respawn)"/>

  <node pkg="nodelet" type="nodelet" name="$(arg name)" output="screen"
        args="load centerpose_track/TrackerNodelet $(arg manager_name)" respawn="$(arg respawn)">
    <rosparam command="load" file="$(arg config)" subst_value="true"/>
    <param if="$(eval model != '')" name="model" value="$(arg model)"/>
    <param if="$(eval model_description != '')" name="model_description" value="$(arg model_description)"/>
    <remap from="image" to="$(arg camera)/$(arg image)"/>
  </node>
</launch>
