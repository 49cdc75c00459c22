# trainer_core: DDAFT's episode sampler, the assigner that hands episodes to workers, and the models fitted from experience (no DDS).
add_library(trainer_core ddaft.cc assigner.cc experience.cc trainer_store.cc trainer_config.cc policy_learner.cc)
add_library(mnemo::trainer_core ALIAS trainer_core)
target_include_directories(trainer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trainer_core PUBLIC mnemo::proto mnemo::core mnemo::planning mnemo::store PRIVATE mnemo::warnings)

# trainer_service: learning, publishing and handing out, driven by messages (no participant, no
# readers or writers).
add_library(trainer_service trainer_service.cc)
add_library(mnemo::trainer_service ALIAS trainer_service)
target_link_libraries(trainer_service PUBLIC trainer_core mnemo::dds mnemo::world_msg PRIVATE mnemo::warnings)

add_executable(trainer main.cc trainer_node.cc)
target_link_libraries(trainer PRIVATE trainer_service mnemo::service mnemo::dds mnemo::warnings)

# Installed under lib/mnemo/: the CLI starts it (core/paths.h), users rarely do.
install(TARGETS trainer RUNTIME DESTINATION ${MNEMO_INSTALL_SERVICEDIR})
