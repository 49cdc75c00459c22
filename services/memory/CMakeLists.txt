# memory_core: the EPM without DDS: ops and their text form, M^t, the geometric and vlm proposers, Ceres
# centroid refinement, perception metrics, the on-disk store.
add_library(memory_core ops.cc memory.cc centroid_refiner.cc geometric_proposer.cc vlm_proposer.cc perception_metrics.cc memory_store.cc
  detections.cc memory_config.cc epm_dataset.cc)
add_library(mnemo::memory_core ALIAS memory_core)
target_include_directories(memory_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(memory_core PUBLIC Eigen3::Eigen mnemo::core mnemo::proto mnemo::llm mnemo::planning PRIVATE Ceres::ceres opencv_core opencv_imgproc opencv_imgcodecs mnemo::warnings)

# memory_msg: the core's view of its DDS messages (metrics of a published state).
add_library(memory_msg memory_msg.cc)
add_library(mnemo::memory_msg ALIAS memory_msg)
target_link_libraries(memory_msg PUBLIC memory_core mnemo::dds PRIVATE mnemo::warnings)

# memory_service: the per-robot state machine the node feeds (no participant, no readers or writers).
add_library(memory_service memory_service.cc)
add_library(mnemo::memory_service ALIAS memory_service)
target_link_libraries(memory_service PUBLIC memory_core memory_msg PRIVATE mnemo::warnings)

add_executable(memory main.cc memory_node.cc)
target_link_libraries(memory PRIVATE memory_service mnemo::service mnemo::dds opencv_core mnemo::warnings)

# Installed under lib/mnemo/: the CLI starts it (core/paths.h), users rarely do.
install(TARGETS memory RUNTIME DESTINATION ${MNEMO_INSTALL_SERVICEDIR})
