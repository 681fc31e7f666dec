// Standalone node: loads centerpose_track/TrackerNodelet into this process, so
// the node and the nodelet run exactly the same code.
#include <nodelet/loader.h>
#include <ros/ros.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, "centerpose_tracker");
  nodelet::Loader loader;
  nodelet::M_string remappings(ros::names::getRemappings());
  nodelet::V_string my_argv(argv + 1, argv + argc);
  if (!loader.load(ros::this_node::getName(), "centerpose_track/TrackerNodelet", remappings, my_argv)) {
    ROS_FATAL("centerpose_tracker: could not load centerpose_track/TrackerNodelet (see the error above)");
    return 1;
  }
  ros::spin();
  return 0;
}
