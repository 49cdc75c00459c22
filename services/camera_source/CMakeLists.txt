# camera_source_core: plain C++ (simulated robot, TUM replay, frame codecs); no DDS.
add_library(camera_source_core sim_source.cc tum_replay.cc frame_codec.cc camera_source_config.cc)
add_library(mnemo::camera_source_core ALIAS camera_source_core)
target_include_directories(camera_source_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(camera_source_core PUBLIC mnemo::world mnemo::core mnemo::proto PRIVATE opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
  mnemo::warnings)

# The DDS node and main.
# Its messages from core types (camera_source_msg.h): pure conversions, unit-tested.
add_library(camera_source_msg camera_source_msg.cc)
add_library(mnemo::camera_source_msg ALIAS camera_source_msg)
target_include_directories(camera_source_msg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(camera_source_msg PUBLIC camera_source_core mnemo::dds mnemo::world_msg PRIVATE mnemo::warnings)

# sim_service: the simulated robot's state machine (no participant, no readers or writers).
add_library(camera_source_service sim_service.cc)
add_library(mnemo::camera_source_service ALIAS camera_source_service)
target_link_libraries(camera_source_service PUBLIC camera_source_msg PRIVATE mnemo::warnings)

add_executable(camera_source main.cc camera_source_node.cc camera_edge.cc replay_node.cc ros2_backend.cc)
target_link_libraries(camera_source PRIVATE camera_source_service mnemo::service mnemo::dds mnemo::world_msg mnemo::ros2 mnemo::warnings)

# Installed under lib/mnemo/: the CLI starts it (core/paths.h), users rarely do.
install(TARGETS camera_source RUNTIME DESTINATION ${MNEMO_INSTALL_SERVICEDIR})
