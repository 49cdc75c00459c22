# Per-service tests: unit tests of each core, and system tests of the real process.
mnemo_add_test(NAME camera_source_test LABELS unit
  SOURCES camera_source/tum_replay_test.cc camera_source/sim_source_test.cc camera_source/camera_source_config_test.cc
  LIBS mnemo::camera_source_core opencv_core opencv_imgcodecs)
mnemo_add_test(NAME camera_source_msg_test LABELS unit
  SOURCES camera_source/camera_source_msg_test.cc
  LIBS mnemo::camera_source_msg mnemo::dds)
mnemo_add_test(NAME camera_source_service_test LABELS unit
  SOURCES camera_source/sim_service_test.cc
  LIBS mnemo::camera_source_service)
mnemo_add_test(NAME camera_source_system_test LABELS system TIMEOUT 180
  SOURCES camera_source/camera_source_system_test.cc
  LIBS mnemo::dds mnemo::camera_source_core)
add_dependencies(camera_source_system_test camera_source)
mnemo_add_test(NAME memory_test LABELS unit
  SOURCES memory/ops_test.cc memory/memory_test.cc memory/geometric_proposer_test.cc memory/detections_test.cc
    memory/memory_config_test.cc memory/epm_dataset_test.cc
  LIBS mnemo::memory_core)
mnemo_add_test(NAME memory_msg_test LABELS unit
  SOURCES memory/memory_msg_test.cc
  LIBS mnemo::memory_msg mnemo::dds)
mnemo_add_test(NAME memory_service_test LABELS unit
  SOURCES memory/memory_service_test.cc
  LIBS mnemo::memory_service)
mnemo_add_test(NAME memory_system_test LABELS system TIMEOUT 180
  SOURCES memory/memory_system_test.cc
  LIBS mnemo::dds mnemo::memory_msg)
add_dependencies(memory_system_test camera_source memory)
mnemo_add_test(NAME planner_test LABELS unit
  SOURCES planner/planner_config_test.cc
  LIBS mnemo::planner_core)
mnemo_add_test(NAME planner_service_test LABELS unit
  SOURCES planner/planner_service_test.cc
  LIBS mnemo::planner_service)
mnemo_add_test(NAME planner_system_test LABELS system TIMEOUT 120
  SOURCES planner/planner_system_test.cc
  LIBS mnemo::dds mnemo::planning mnemo::world_msg)
add_dependencies(planner_system_test planner camera_source)
find_package(SQLite3 REQUIRED)
mnemo_add_test(NAME feedback_test LABELS unit
  SOURCES feedback/collector_test.cc feedback/feedback_config_test.cc
  LIBS mnemo::feedback_core SQLite::SQLite3 nlohmann_json::nlohmann_json)
mnemo_add_test(NAME feedback_msg_test LABELS unit
  SOURCES feedback/feedback_msg_test.cc
  LIBS mnemo::feedback_msg mnemo::dds)
mnemo_add_test(NAME feedback_service_test LABELS unit
  SOURCES feedback/feedback_service_test.cc
  LIBS mnemo::feedback_service)
mnemo_add_test(NAME feedback_system_test LABELS system TIMEOUT 180
  SOURCES feedback/feedback_system_test.cc
  LIBS mnemo::dds mnemo::feedback_core SQLite::SQLite3)
add_dependencies(feedback_system_test feedback)
mnemo_add_test(NAME trainer_test LABELS unit
  SOURCES trainer/trainer_test.cc trainer/assigner_test.cc trainer/trainer_store_test.cc trainer/trainer_config_test.cc
    trainer/policy_learner_test.cc
  LIBS mnemo::trainer_core SQLite::SQLite3)
mnemo_add_test(NAME trainer_service_test LABELS unit
  SOURCES trainer/trainer_service_test.cc
  LIBS mnemo::trainer_service)
mnemo_add_test(NAME detector_test LABELS unit
  SOURCES detector/detector_test.cc
  LIBS mnemo::detector_core)
