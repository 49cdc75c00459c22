# The mnemo CLI: one file per verb (commands.h lists those without a header of their own), the
# benches (bench_*.cc), and the episode path every run and bench takes (stack.cc).
# Top-down home maps (`mnemo draw home`, the run report), a library of its own for its unit test.
add_library(mnemo_home_map mnemo/home_map.cc)
add_library(mnemo::home_map ALIAS mnemo_home_map)
target_include_directories(mnemo_home_map PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/mnemo)
target_link_libraries(mnemo_home_map PUBLIC mnemo::world opencv_core PRIVATE opencv_imgproc mnemo::warnings)

add_executable(mnemo mnemo/main.cc
  mnemo/topics.cc mnemo/echo.cc mnemo/hz.cc mnemo/record.cc mnemo/play.cc mnemo/shm_clean.cc mnemo/health.cc
  mnemo/up.cc mnemo/task.cc mnemo/run.cc mnemo/replay.cc mnemo/export.cc mnemo/export_epm.cc mnemo/eval.cc mnemo/draw.cc mnemo/ros2.cc
  mnemo/dds_tools.cc mnemo/stack.cc mnemo/stack_args.cc mnemo/stack_supervise.cc mnemo/stack_observe.cc
  mnemo/stack_drive.cc mnemo/launch.cc mnemo/training_homes.cc mnemo/report.cc
  mnemo/bench_util.cc mnemo/bench_llm.cc mnemo/bench_perception.cc mnemo/bench_transport.cc mnemo/bench_iceoryx.cc
  mnemo/bench_world.cc mnemo/bench_memory.cc mnemo/bench_search.cc mnemo/bench_tasks.cc mnemo/bench_train.cc
  mnemo/bench_scale.cc mnemo/bench_recovery.cc)
target_link_libraries(mnemo PRIVATE mnemo::home_map mnemo::service mnemo::dds mnemo::world_msg mnemo::core mnemo::world mnemo::camera_source_core mnemo::memory_core mnemo::memory_msg mnemo::planning mnemo::planner_core mnemo::feedback_core mnemo::trainer_core mnemo::detector_core mnemo::idl mnemo::mcap mnemo::llm mnemo::ros2 mnemo::ros2_names CLI11::CLI11
  nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs mnemo::warnings)
add_dependencies(mnemo camera_source memory planner detector)
# Debian's iceoryx 2.0: the shared-memory floor `mnemo bench transport` measures DDS against.
find_package(iceoryx_posh CONFIG REQUIRED)
target_link_libraries(mnemo PRIVATE iceoryx_posh::iceoryx_posh iceoryx_posh::iceoryx_posh_roudi)

install(TARGETS mnemo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
