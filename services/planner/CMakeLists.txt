# planner_core: task -> steps (programs of skill calls with target states); no DDS.
add_library(planner_core task_planner.cc llm_planner.cc step_gate.cc planner_config.cc)
add_library(mnemo::planner_core ALIAS planner_core)
target_include_directories(planner_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(planner_core PUBLIC mnemo::planning mnemo::proto mnemo::llm PRIVATE mnemo::warnings)

# planner_service: the per-robot state machine the node feeds, and its message conversions (no
# participant, no readers or writers).
add_library(planner_service planner_service.cc planner_msg.cc)
add_library(mnemo::planner_service ALIAS planner_service)
target_link_libraries(planner_service PUBLIC planner_core mnemo::dds PRIVATE mnemo::warnings)

add_executable(planner main.cc planner_node.cc)
target_link_libraries(planner PRIVATE planner_service mnemo::service mnemo::dds mnemo::warnings)

# Installed under lib/mnemo/: the CLI starts it (core/paths.h), users rarely do.
install(TARGETS planner RUNTIME DESTINATION ${MNEMO_INSTALL_SERVICEDIR})
