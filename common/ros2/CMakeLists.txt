# mnemo_ros2_names: what ROS 2 derives from a message definition, without DDS: .msg parsing, REP
# 2011 type hashes, rosbag2's ros2msg schema text, mnemo_msgs generated from mnemo's IDL, and the
# rt/... and pkg::msg::dds_::T_ names. ROS 2's standard .msg files (idl/ros2/msg) are compiled in.
set(ros2_msg_root ${MNEMO_SOURCE_DIR}/idl/ros2/msg)
file(GLOB_RECURSE ros2_msg_files RELATIVE ${ros2_msg_root} CONFIGURE_DEPENDS ${ros2_msg_root}/*.msg)
list(SORT ros2_msg_files)
set(ros2_msg_deps)
foreach(f IN LISTS ros2_msg_files)
  list(APPEND ros2_msg_deps ${ros2_msg_root}/${f})
endforeach()
set(ros2_msgs_cc ${CMAKE_CURRENT_BINARY_DIR}/ros2_msgs.cc)
add_custom_command(OUTPUT ${ros2_msgs_cc}
  COMMAND ${CMAKE_COMMAND} -DOUT=${ros2_msgs_cc} -DROOT=${ros2_msg_root} "-DFILES=${ros2_msg_files}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_msgs.cmake
  DEPENDS ${ros2_msg_deps} ${CMAKE_CURRENT_SOURCE_DIR}/embed_msgs.cmake
  COMMENT "embedding the ROS 2 message definitions" VERBATIM)
find_package(OpenSSL REQUIRED)
add_library(mnemo_ros2_names interfaces.cc mnemo_msgs.cc names.cc ${ros2_msgs_cc})
add_library(mnemo::ros2_names ALIAS mnemo_ros2_names)
target_include_directories(mnemo_ros2_names PUBLIC ${MNEMO_SOURCE_DIR}/common)
target_link_libraries(mnemo_ros2_names PUBLIC mnemo::idl PRIVATE mnemo::core OpenSSL::Crypto mnemo::warnings)

# mnemo_ros2: ROS 2 mode's DDS side: the mirror topics in ROS 2's standard types (fastddsgen's of
# idl/ros2/idl) and the ROS 2 camera input.
add_library(mnemo_ros2 convert.cc mirrors.cc tf_buffer.cc rgbd_assembler.cc ros2_camera.cc)
add_library(mnemo::ros2 ALIAS mnemo_ros2)
target_include_directories(mnemo_ros2 PUBLIC ${MNEMO_SOURCE_DIR}/common)
target_link_libraries(mnemo_ros2 PUBLIC mnemo::dds mnemo::ros2_msgs mnemo::ros2_names mnemo::proto Eigen3::Eigen PRIVATE mnemo::warnings)
