# DDS types (fastddsgen) and protobuf schemas (protoc), generated into the build tree at build time.

set(MNEMO_IDL_DIR ${CMAKE_CURRENT_SOURCE_DIR}/mnemo/msg)
set(MNEMO_IDL_FILES common sensor world memory planning feedback training health types perception plain_frame)
# common/ embeds the same files (mnemo::idl, for tools and recordings).
set(MNEMO_IDL_FILES ${MNEMO_IDL_FILES} PARENT_SCOPE)
set(MNEMO_IDL_DIR ${MNEMO_IDL_DIR} PARENT_SCOPE)
set(MNEMO_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated/mnemo/msg)
set(generated_idl ${MNEMO_IDL_FILES})

set(idl_sources)
set(idl_outputs)
set(idl_headers)
foreach(name IN LISTS generated_idl)
  list(APPEND idl_sources ${MNEMO_IDL_DIR}/${name}.idl)
  foreach(suffix .cxx PubSubTypes.cxx)
    list(APPEND idl_outputs ${MNEMO_IDL_OUT}/${name}${suffix})
  endforeach()
  # The headers are outputs too: without them ninja does not know that a changed IDL file
  # changes what every includer compiled against (an object built on the old layout read a new
  # sample's string lengths from the wrong offsets).
  foreach(suffix .h PubSubTypes.h)
    list(APPEND idl_headers ${MNEMO_IDL_OUT}/${name}${suffix})
  endforeach()
endforeach()

# -cs: case-sensitive IDL (`Pose pose;`). No -typeobject, on purpose: Fast DDS 2.9 then sends
# TypeObject/TypeInformation in discovery, which makes Cyclone DDS 0.10 drop every mnemo endpoint
# and crashes Fast DDS participants that lack the types (the stock discovery server included,
# Fast-DDS#3296); and its generated constructors re-register every type on each construction,
# unsynchronised: two threads building messages at once corrupted the heap (measured: "free():
# invalid pointer" in TypeObjectFactory from a reader thread copying an EpisodeRecord). One
# run for all files: each depends on common.idl.
add_custom_command(
  OUTPUT ${idl_outputs} ${idl_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MNEMO_IDL_OUT}
  COMMAND ${MNEMO_FASTDDSGEN} -cs -replace -d ${MNEMO_IDL_OUT} -I ${MNEMO_IDL_DIR} ${idl_sources}
          > ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen.log
  DEPENDS ${idl_sources}
  COMMENT "fastddsgen: generating mnemo::msg types"
  VERBATIM)

add_library(mnemo_msgs ${idl_outputs})
add_library(mnemo::msgs ALIAS mnemo_msgs)
# Users include "mnemo/msg/sensor.h"; the generated files include each other as "common.h".
target_include_directories(mnemo_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated ${MNEMO_IDL_OUT}
  ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_msgs PUBLIC fastrtps fastcdr)
target_compile_options(mnemo_msgs PRIVATE -w)
set_target_properties(mnemo_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ROS 2's standard messages as rmw puts them on the wire (idl/ros2/idl, see idl/ros2/SOURCE.md):
# the types of the ROS 2 mirror topics and of the ROS 2 camera input (common/ros2). One fastddsgen
# run per package into <pkg>/msg/ (the generated headers include "std_msgs/msg/Header.h"); a run
# also writes the packages it includes, which are not its outputs and are not compiled.
set(MNEMO_ROS2_IDL_DIR ${CMAKE_CURRENT_SOURCE_DIR}/ros2/idl)
set(MNEMO_ROS2_IDL_DIR ${MNEMO_ROS2_IDL_DIR} PARENT_SCOPE)
set(MNEMO_ROS2_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated/ros2)
set(ros2_sources)
foreach(pkg builtin_interfaces std_msgs geometry_msgs sensor_msgs tf2_msgs vision_msgs visualization_msgs diagnostic_msgs)
  file(GLOB pkg_idl RELATIVE ${MNEMO_ROS2_IDL_DIR}/${pkg}/msg CONFIGURE_DEPENDS ${MNEMO_ROS2_IDL_DIR}/${pkg}/msg/*.idl)
  set(pkg_inputs)
  set(pkg_outputs)
  foreach(f IN LISTS pkg_idl)
    string(REGEX REPLACE "\\.idl$" "" n ${f})
    list(APPEND pkg_inputs ${MNEMO_ROS2_IDL_DIR}/${pkg}/msg/${f})
    foreach(suffix .cxx PubSubTypes.cxx .h PubSubTypes.h)
      list(APPEND pkg_outputs ${MNEMO_ROS2_OUT}/${pkg}/msg/${n}${suffix})
    endforeach()
  endforeach()
  add_custom_command(
    OUTPUT ${pkg_outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MNEMO_ROS2_OUT}/${pkg}/msg
    COMMAND ${MNEMO_FASTDDSGEN} -cs -replace -d ${MNEMO_ROS2_OUT}/${pkg}/msg -I ${MNEMO_ROS2_IDL_DIR} ${pkg_inputs}
            > ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen_${pkg}.log
    DEPENDS ${pkg_inputs}
    WORKING_DIRECTORY ${MNEMO_ROS2_IDL_DIR}
    COMMENT "fastddsgen: generating ROS 2 ${pkg} types"
    VERBATIM)
  list(FILTER pkg_outputs INCLUDE REGEX "\\.cxx$")
  list(APPEND ros2_sources ${pkg_outputs})
endforeach()
add_library(mnemo_ros2_msgs ${ros2_sources})
add_library(mnemo::ros2_msgs ALIAS mnemo_ros2_msgs)
target_include_directories(mnemo_ros2_msgs PUBLIC ${MNEMO_ROS2_OUT})
target_link_libraries(mnemo_ros2_msgs PUBLIC fastrtps fastcdr)
target_compile_options(mnemo_ros2_msgs PRIVATE -w)
set_target_properties(mnemo_ros2_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_subdirectory(proto)
