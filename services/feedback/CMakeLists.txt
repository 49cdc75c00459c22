# feedback_core: the RLEF collector without DDS: episode trees, completion (stored by mnemo::store),
# dataset export.
add_library(feedback_core collector.cc datasets.cc feedback_config.cc)
add_library(mnemo::feedback_core ALIAS feedback_core)
target_include_directories(feedback_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(feedback_core PUBLIC mnemo::proto mnemo::core mnemo::store PRIVATE mnemo::planning nlohmann_json::nlohmann_json mnemo::warnings)

add_library(feedback_msg feedback_msg.cc)
add_library(mnemo::feedback_msg ALIAS feedback_msg)
target_include_directories(feedback_msg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(feedback_msg PUBLIC feedback_core mnemo::dds PRIVATE mnemo::warnings)

# feedback_service: the collector over its store, driven by events (no participant, no readers or
# writers).
add_library(feedback_service feedback_service.cc)
add_library(mnemo::feedback_service ALIAS feedback_service)
target_link_libraries(feedback_service PUBLIC feedback_msg PRIVATE mnemo::warnings)

add_executable(feedback main.cc feedback_node.cc)
target_link_libraries(feedback PRIVATE feedback_service mnemo::service mnemo::dds mnemo::warnings)

# Installed under lib/mnemo/: the CLI starts it (core/paths.h), users rarely do.
install(TARGETS feedback RUNTIME DESTINATION ${MNEMO_INSTALL_SERVICEDIR})
