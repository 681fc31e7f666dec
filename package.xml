<?xml version="1.0"?>
<package format="3">
  <name>centerpose_track</name>
  <version>0.1.0</version>
  <description>
    Category-level 6-DoF object pose tracking from a monocular RGB stream
    (CenterPoseTrack, ICRA 2022): a tracklet-conditioned keypoint network, Bayesian
    fusion of keypoint estimates, a Kalman filter on the cuboid corners, a Bayesian
    filter on the dimensions and PnP. Publishes poses with covariance, cuboid
    dimensions with uncertainty, track ids and tf frames.
  </description>
  <maintainer email="maintainers@centerpose-track.invalid">centerpose_track maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_depend>nlohmann-json-dev</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>image_transport</depend>
  <depend>image_geometry</depend>
  <depend>cv_bridge</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>tf2_eigen</depend>
  <depend>rosbag</depend>
  <depend>eigen</depend>
  <depend>libopencv-dev</depend>
  <depend>yaml-cpp</depend>
  <depend>boost</depend>
  <!-- the real-footage annotation tool (model-based tracker) and its footage -->
  <build_depend>visp</build_depend>
  <test_depend>visp-images-data</test_depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
