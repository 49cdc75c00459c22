# feedback_core: the RLEF collector without DDS: episode trees, completion (stored by mnemo::store),
# dataset export.
add_library(feedback_core collector.cc datasets.cc)
add_library(mnemo::feedback_core ALIAS feedback_core)
target_include_directories(feedback_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(feedback_core PUBLIC mnemo::proto mnemo::store PRIVATE mnemo::planning nlohmann_json::nlohmann_json mnemo::warnings)

add_executable(feedback main.cc feedback_node.cc)
target_link_libraries(feedback PRIVATE feedback_core mnemo::service mnemo::dds mnemo::warnings)

# Installed under lib/mnemo/: the CLI starts it (core/paths.h), users rarely do.
install(TARGETS feedback RUNTIME DESTINATION ${MNEMO_INSTALL_SERVICEDIR})
