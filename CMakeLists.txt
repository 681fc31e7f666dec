cmake_minimum_required(VERSION 3.16)
project(centerpose_track)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(catkin REQUIRED COMPONENTS
  roscpp nodelet pluginlib std_msgs geometry_msgs sensor_msgs visualization_msgs
  diagnostic_msgs diagnostic_updater image_transport image_geometry cv_bridge
  tf2 tf2_ros tf2_geometry_msgs tf2_eigen rosbag message_generation)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d dnn videoio freetype)
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Boost REQUIRED COMPONENTS program_options)

add_message_files(FILES TrackedCuboid.msg TrackedCuboidArray.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES centerpose_track_core centerpose_track_io centerpose_track_eval
            centerpose_track_render centerpose_track_nodelet
  CATKIN_DEPENDS roscpp nodelet std_msgs geometry_msgs sensor_msgs visualization_msgs
                 diagnostic_msgs diagnostic_updater image_transport image_geometry
                 cv_bridge tf2 tf2_ros tf2_geometry_msgs tf2_eigen message_runtime
  DEPENDS EIGEN3 OpenCV)

# ---------------------------------------------------------------------------
# Layer 1: the ROS-free libraries (Eigen + OpenCV only). Their include path has
# no ROS directory, so a ROS header in them fails the build.
# ---------------------------------------------------------------------------
set(CPT_CORE_INCLUDES ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# One library per folder of src/.
file(GLOB CPT_CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp)
add_library(centerpose_track_core ${CPT_CORE_SOURCES})
target_include_directories(centerpose_track_core PUBLIC ${CPT_CORE_INCLUDES})
target_link_libraries(centerpose_track_core PUBLIC ${OpenCV_LIBS})

file(GLOB CPT_IO_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
add_library(centerpose_track_io ${CPT_IO_SOURCES})
target_include_directories(centerpose_track_io PUBLIC ${CPT_CORE_INCLUDES})
target_link_libraries(centerpose_track_io PUBLIC centerpose_track_core nlohmann_json::nlohmann_json yaml-cpp)

file(GLOB CPT_EVAL_SOURCES CONFIGURE_DEPENDS src/eval/*.cpp)
add_library(centerpose_track_eval ${CPT_EVAL_SOURCES})
target_include_directories(centerpose_track_eval PUBLIC ${CPT_CORE_INCLUDES})
target_link_libraries(centerpose_track_eval PUBLIC centerpose_track_core centerpose_track_io)

file(GLOB CPT_RENDER_SOURCES CONFIGURE_DEPENDS src/render/*.cpp)
add_library(centerpose_track_render ${CPT_RENDER_SOURCES})
target_include_directories(centerpose_track_render PUBLIC ${CPT_CORE_INCLUDES})
target_link_libraries(centerpose_track_render PUBLIC centerpose_track_core centerpose_track_io)

set(CPT_ROS_FREE_LIBS centerpose_track_core centerpose_track_io centerpose_track_eval centerpose_track_render)

# ROS-free command-line tools: one executable per src/tools/<name>.cpp.
file(GLOB CPT_TOOL_SOURCES CONFIGURE_DEPENDS src/tools/*.cpp)
foreach(tool_src ${CPT_TOOL_SOURCES})
  get_filename_component(tool ${tool_src} NAME_WE)
  add_executable(${tool} ${tool_src})
  target_link_libraries(${tool} ${CPT_ROS_FREE_LIBS} Boost::program_options)
  target_compile_definitions(${tool} PRIVATE CPT_DEFAULT_MODEL="${PROJECT_SOURCE_DIR}/models/box.onnx")
  install(TARGETS ${tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

# Tools on ViSP (Debian libvisp-dev): the model-based tracker that annotates the
# real sequences (scripts/real_sequences.sh). Not part of the node.
find_package(VISP REQUIRED COMPONENTS visp_core visp_mbt visp_klt visp_me)
file(GLOB CPT_VISP_TOOL_SOURCES CONFIGURE_DEPENDS src/visp_tools/*.cpp)
foreach(tool_src ${CPT_VISP_TOOL_SOURCES})
  get_filename_component(tool ${tool_src} NAME_WE)
  add_executable(${tool} ${tool_src})
  target_include_directories(${tool} SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
  target_link_libraries(${tool} ${CPT_ROS_FREE_LIBS} ${VISP_LIBRARIES} Boost::program_options)
  install(TARGETS ${tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

# ---------------------------------------------------------------------------
# Layer 2: the nodelet on top of the core, and layer 3: the node that loads it.
# ---------------------------------------------------------------------------
file(GLOB CPT_ROS_SOURCES CONFIGURE_DEPENDS src/ros/*.cpp)
add_library(centerpose_track_nodelet ${CPT_ROS_SOURCES})
target_include_directories(centerpose_track_nodelet PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(centerpose_track_nodelet ${CPT_ROS_FREE_LIBS} ${catkin_LIBRARIES} yaml-cpp)
add_dependencies(centerpose_track_nodelet ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})

add_executable(tracker_node src/nodes/tracker_node.cpp)
target_include_directories(tracker_node PRIVATE include ${catkin_INCLUDE_DIRS})
target_link_libraries(tracker_node ${catkin_LIBRARIES})

# ROS tools (bag writer, demo report): one executable per src/ros_tools/<name>.cpp.
file(GLOB CPT_ROS_TOOL_SOURCES CONFIGURE_DEPENDS src/ros_tools/*.cpp)
foreach(tool_src ${CPT_ROS_TOOL_SOURCES})
  get_filename_component(tool ${tool_src} NAME_WE)
  add_executable(${tool} ${tool_src})
  target_include_directories(${tool} PRIVATE include ${catkin_INCLUDE_DIRS})
  target_link_libraries(${tool} centerpose_track_nodelet ${CPT_ROS_FREE_LIBS} ${catkin_LIBRARIES})
  add_dependencies(${tool} ${PROJECT_NAME}_generate_messages_cpp)
  install(TARGETS ${tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

install(TARGETS centerpose_track_core centerpose_track_io centerpose_track_eval
                centerpose_track_render centerpose_track_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS tracker_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config models DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
file(GLOB CPT_PY_SCRIPTS CONFIGURE_DEPENDS scripts/*.py)
if(CPT_PY_SCRIPTS)
  catkin_install_python(PROGRAMS ${CPT_PY_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# ---------------------------------------------------------------------------
# Tests: every test/unit/test_*.cpp is a gtest of the ROS-free libraries (no
# roscore); every test/ros/*.test is a rostest.
# ---------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  file(GLOB CPT_GTEST_SOURCES CONFIGURE_DEPENDS test/unit/test_*.cpp)
  foreach(test_src ${CPT_GTEST_SOURCES})
    get_filename_component(test_name ${test_src} NAME_WE)
    catkin_add_gtest(${test_name} ${test_src} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    target_link_libraries(${test_name} ${CPT_ROS_FREE_LIBS} gtest_main)
    target_compile_definitions(${test_name} PRIVATE CPT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()

  # The real-footage test runs the tools it checks.
  if(TARGET test_real_footage)
    add_dependencies(test_real_footage track_video evaluate)
    target_compile_definitions(test_real_footage PRIVATE CPT_TRACK_VIDEO="$<TARGET_FILE:track_video>"
                                                         CPT_EVALUATE="$<TARGET_FILE:evaluate>")
  endif()

  # Bag writer read-back: rosbag needs no master, so a plain gtest that runs
  # sequence_to_bag on a tiny rendered sequence.
  catkin_add_gtest(test_bag_tool test/bag/test_bag_tool.cpp WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  if(TARGET test_bag_tool)
    target_include_directories(test_bag_tool PRIVATE include ${catkin_INCLUDE_DIRS})
    target_link_libraries(test_bag_tool ${CPT_ROS_FREE_LIBS} ${catkin_LIBRARIES})
    add_dependencies(test_bag_tool sequence_to_bag ${PROJECT_NAME}_generate_messages_cpp)
    target_compile_definitions(test_bag_tool PRIVATE CPT_SEQUENCE_TO_BAG="$<TARGET_FILE:sequence_to_bag>")
  endif()

  find_package(rostest REQUIRED)
  # C++ rostest nodes: one per test/ros/<name>.cpp.
  file(GLOB CPT_ROSTEST_NODES CONFIGURE_DEPENDS test/ros/*.cpp)
  foreach(node_src ${CPT_ROSTEST_NODES})
    get_filename_component(node ${node_src} NAME_WE)
    catkin_add_executable_with_gtest(${node} ${node_src} EXCLUDE_FROM_ALL)
    target_include_directories(${node} PRIVATE include ${catkin_INCLUDE_DIRS})
    target_link_libraries(${node} centerpose_track_nodelet ${CPT_ROS_FREE_LIBS} ${catkin_LIBRARIES})
    add_dependencies(${node} ${PROJECT_NAME}_generate_messages_cpp)
    add_dependencies(tests ${node})
  endforeach()
  file(GLOB CPT_ROSTESTS CONFIGURE_DEPENDS test/ros/*.test)
  foreach(rostest_file ${CPT_ROSTESTS})
    add_rostest(${rostest_file})
  endforeach()

  # Benchmarks (Google Benchmark): one per bench/<name>.cpp, built with the
  # tests (`catkin_make tests`) but never run by them.
  find_package(benchmark REQUIRED)
  file(GLOB CPT_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  foreach(bench_src ${CPT_BENCH_SOURCES})
    get_filename_component(bench ${bench_src} NAME_WE)
    add_executable(${bench} EXCLUDE_FROM_ALL ${bench_src})
    target_link_libraries(${bench} ${CPT_ROS_FREE_LIBS} benchmark::benchmark)
    add_dependencies(tests ${bench})
  endforeach()
endif()
