# mnemo_core: plain C++ (no DDS): config, logging, shutdown, counters, subprocesses, domain leases.
add_library(mnemo_core
  core/config.cc core/counters.cc core/domain_lease.cc core/hungarian.cc core/logging.cc core/shutdown.cc
  core/subprocess.cc core/text.cc)
add_library(mnemo::core ALIAS mnemo_core)
target_include_directories(mnemo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_core PUBLIC mnemo::proto spdlog::spdlog Threads::Threads PRIVATE mnemo::warnings)

# mnemo_dds: the Fast DDS edge: participant, typed endpoints, conversions, health.
add_library(mnemo_dds dds/participant.cc dds/endpoint.cc dds/topics.cc dds/convert.cc dds/health_publisher.cc)
add_library(mnemo::dds ALIAS mnemo_dds)
target_include_directories(mnemo_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_dds PUBLIC mnemo::core mnemo::msgs Eigen3::Eigen fastrtps PRIVATE mnemo::warnings)
target_compile_definitions(mnemo_dds PRIVATE
  MNEMO_SOURCE_PROFILES="${MNEMO_SOURCE_DIR}/deploy/fastdds/mnemo_profiles.xml"
  MNEMO_INSTALL_PROFILES="${CMAKE_INSTALL_PREFIX}/share/mnemo/fastdds/mnemo_profiles.xml"
  MNEMO_VERSION="${PROJECT_VERSION}")

# mnemo_service: the shared runtime of every service main().
add_library(mnemo_service service/service_runtime.cc)
add_library(mnemo::service ALIAS mnemo_service)
target_include_directories(mnemo_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_service PUBLIC mnemo::dds mnemo::core CLI11::CLI11 PRIVATE mnemo::warnings)

# mnemo_world: the simulated home (no DDS): ProcTHOR statistics, generator, grid, skills,
# rendering, detectors. Only camera_source, benchmarks and evaluation link it.
add_library(mnemo_world world/household_stats.cc world/home_generator.cc world/grid.cc world/world.cc world/tasks.cc
  world/renderer.cc world/detector.cc world/raycast.cc)
add_library(mnemo::world ALIAS mnemo_world)
target_include_directories(mnemo_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_world PUBLIC Eigen3::Eigen mnemo::core PRIVATE nlohmann_json::nlohmann_json mnemo::warnings)
target_compile_definitions(mnemo_world PRIVATE MNEMO_PROCTHOR_DIR="${CMAKE_CURRENT_SOURCE_DIR}/world/data/procthor")
