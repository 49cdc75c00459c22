# mnemo_core: plain C++ (no DDS): config, logging, shutdown, the heap, counters, subprocesses, domain leases,
# where the installed files are, and the version with the commit it was built from.
set(version_cc ${CMAKE_CURRENT_BINARY_DIR}/version.cc)
set(MNEMO_BUILD_COMMIT "" CACHE STRING "the commit to report when building outside a git checkout (default: git's)")
add_custom_target(mnemo_version_cc
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${MNEMO_SOURCE_DIR} -DOUT=${version_cc} -DVERSION=${PROJECT_VERSION}
          -DCOMMIT=${MNEMO_BUILD_COMMIT} -P ${CMAKE_CURRENT_SOURCE_DIR}/core/version.cmake
  BYPRODUCTS ${version_cc}
  COMMENT "" VERBATIM)
add_library(mnemo_core
  core/config.cc core/counters.cc core/domain_lease.cc core/heap.cc core/hungarian.cc core/logging.cc core/shutdown.cc
  core/subprocess.cc core/text.cc core/text_file.cc core/ids.cc core/paths.cc core/mask_runs.cc core/failure_cause.cc core/quarantine.cc core/service_context.cc ${version_cc})
add_dependencies(mnemo_core mnemo_version_cc)
add_library(mnemo::core ALIAS mnemo_core)
target_include_directories(mnemo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_core PUBLIC mnemo::proto spdlog::spdlog Threads::Threads PRIVATE mnemo::warnings)

# mnemo_idl: IDL schemas and CDR -> JSON without compiled types (no DDS), and mnemo's own IDL
# text embedded at build time for the mnemo/types topic, recordings and `mnemo echo`.
set(idl_text_cc ${CMAKE_CURRENT_BINARY_DIR}/idl_text.cc)
set(idl_text_deps)
foreach(name IN LISTS MNEMO_IDL_FILES)
  list(APPEND idl_text_deps ${MNEMO_IDL_DIR}/${name}.idl)
endforeach()
add_custom_command(OUTPUT ${idl_text_cc}
  COMMAND ${CMAKE_COMMAND} -DOUT=${idl_text_cc} -DIDL_DIR=${MNEMO_IDL_DIR} "-DFILES=${MNEMO_IDL_FILES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/idl/embed_idl.cmake
  DEPENDS ${idl_text_deps} ${CMAKE_CURRENT_SOURCE_DIR}/idl/embed_idl.cmake
  COMMENT "embedding the IDL text" VERBATIM)
add_library(mnemo_idl idl/schema.cc idl/cdr_json.cc idl/builtin.cc ${idl_text_cc})
add_library(mnemo::idl ALIAS mnemo_idl)
target_include_directories(mnemo_idl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_idl PUBLIC nlohmann_json::nlohmann_json PRIVATE mnemo::warnings)

# ROS 2 names, type hashes and message definitions (no DDS): mnemo_ros2_names.
add_subdirectory(ros2)

# mnemo_mcap: MCAP recordings (write, read, CRC-checked; no DDS).
add_library(mnemo_mcap record/mcap.cc)
add_library(mnemo::mcap ALIAS mnemo_mcap)
target_include_directories(mnemo_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_mcap PRIVATE ZLIB::ZLIB mnemo::warnings)

# mnemo_dds: the Fast DDS edge: participant, typed endpoints, conversions, health.
add_library(mnemo_dds dds/participant.cc dds/endpoint.cc dds/topics.cc dds/convert.cc dds/health_publisher.cc dds/validate.cc
  dds/skills.cc dds/raw_type.cc dds/type_announcer.cc dds/contract.cc dds/plain_frame.cc)
add_library(mnemo::dds ALIAS mnemo_dds)
target_include_directories(mnemo_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_dds PUBLIC mnemo::core mnemo::msgs Eigen3::Eigen fastrtps PRIVATE mnemo::idl mnemo::ros2_names mnemo::warnings)

# mnemo_service: the shared runtime of every service main().
add_library(mnemo_service service/service_runtime.cc)
add_library(mnemo::service ALIAS mnemo_service)
target_include_directories(mnemo_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_service PUBLIC mnemo::dds mnemo::core mnemo::ros2 CLI11::CLI11 PRIVATE mnemo::warnings)

# mnemo_world: the simulated home (no DDS): ProcTHOR statistics, generator, grid, skills,
# rendering, detectors. Only camera_source, benchmarks and evaluation link it.
# mnemo_geometry: occupancy grids and shortest paths (planner and simulator alike).
add_library(mnemo_geometry geometry/grid.cc)
add_library(mnemo::geometry ALIAS mnemo_geometry)
target_include_directories(mnemo_geometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_geometry PUBLIC Eigen3::Eigen PRIVATE mnemo::warnings)

add_library(mnemo_world world/household_stats.cc world/home_generator.cc world/world.cc world/tasks.cc
  world/renderer.cc world/depth_noise.cc world/detector.cc world/raycast.cc)
add_library(mnemo::world ALIAS mnemo_world)
# The noise and raster kernels must round as their portable forms do: no fused multiply-adds, even where
# a build enables FMA (-march=native).
set_source_files_properties(world/depth_noise.cc world/renderer.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_include_directories(mnemo_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_world PUBLIC Eigen3::Eigen mnemo::core mnemo::geometry PRIVATE nlohmann_json::nlohmann_json mnemo::warnings)

# mnemo_planning: what planner and trainer share: likelihood models, object search, programs.
add_library(mnemo_planning planning/likelihood.cc planning/llm_likelihood.cc planning/object_search.cc planning/receptacle_map.cc
  planning/miss_model.cc planning/label_model.cc planning/program.cc planning/prompts.cc planning/step_model.cc)
add_library(mnemo::planning ALIAS mnemo_planning)
target_include_directories(mnemo_planning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_planning PUBLIC mnemo::geometry mnemo::core mnemo::proto mnemo::llm PRIVATE Ceres::ceres mnemo::warnings)

# mnemo_world_msg: world task types <-> their DDS messages (for the CLI, camera_source, feedback).
add_library(mnemo_world_msg dds/world_msg.cc)
add_library(mnemo::world_msg ALIAS mnemo_world_msg)
target_link_libraries(mnemo_world_msg PUBLIC mnemo::dds mnemo::world PRIVATE mnemo::warnings)

# mnemo_llm: the OpenAI-compatible chat-completions client the model backends share (no DDS).
# cpp-httplib from Debian (built with OpenSSL, so https endpoints work), nlohmann-json, mnemo_store
# (SQLite) for the response cache, OpenSSL's SHA-256 for its keys.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
find_package(OpenSSL REQUIRED)
find_package(SQLite3 REQUIRED)
add_library(mnemo_llm llm/chat_client.cc)
add_library(mnemo::llm ALIAS mnemo_llm)
target_include_directories(mnemo_llm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_llm PUBLIC mnemo::proto mnemo::core Threads::Threads
  PRIVATE PkgConfig::HTTPLIB OpenSSL::SSL OpenSSL::Crypto mnemo::store nlohmann_json::nlohmann_json mnemo::warnings)

# mnemo_store: the one SQLite wrapper, and the episode store (the feedback database) that the
# collector writes and the trainer and the CLI read (no DDS).
add_library(mnemo_store store/sqlite_db.cc store/episode_store.cc)
add_library(mnemo::store ALIAS mnemo_store)
target_include_directories(mnemo_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mnemo_store PUBLIC mnemo::proto PRIVATE mnemo::core SQLite::SQLite3 mnemo::warnings)
