include(GoogleTest)

# Test support: domain leases, binary paths, process helpers, a test config schema.
add_library(mnemo_test_support support/test_support.cc support/test_config.proto)
add_library(mnemo::test_support ALIAS mnemo_test_support)
protobuf_generate(TARGET mnemo_test_support LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/support ${MNEMO_SOURCE_DIR}/idl/proto
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_include_directories(mnemo_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support
  ${CMAKE_CURRENT_BINARY_DIR}/generated ${CMAKE_CURRENT_BINARY_DIR}/generated/support)
target_link_libraries(mnemo_test_support PUBLIC mnemo::core mnemo::proto GTest::gtest GTest::gmock)
target_compile_definitions(mnemo_test_support PUBLIC
  MNEMO_TEST_BIN_MNEMO="$<TARGET_FILE:mnemo>"
  MNEMO_TEST_BUILD_DIR="${CMAKE_BINARY_DIR}"
  MNEMO_TEST_SOURCE_DIR="${MNEMO_SOURCE_DIR}"
  MNEMO_TEST_VERSION="${PROJECT_VERSION}")

# mnemo_add_test(NAME name SOURCES ... LIBS ... [LABELS ...] [SERIAL]): one gtest binary, each test
# case its own ctest test (so `ctest -j2` spreads them and each gets its own process and domain).
# SERIAL: its tests run alone (RUN_SERIAL), for a test whose load would starve its neighbours.
function(mnemo_add_test)
  cmake_parse_arguments(T "SERIAL" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} mnemo::test_support GTest::gtest_main mnemo::warnings)
  # Unit tests that need no DDS build fast under the sanitizers: CI runs them there too.
  # (One label per test: gtest_discover_tests splits a list of them. `ctest -L unit` matches both.)
  set(labels ${T_LABELS})
  if("unit" IN_LIST T_LABELS AND NOT "mnemo::service" IN_LIST T_LIBS AND NOT "mnemo::dds" IN_LIST T_LIBS)
    add_dependencies(mnemo_unit_tests ${T_NAME})
    set(labels unit-nodds)
  endif()
  set(serial FALSE)
  if(T_SERIAL)
    set(serial TRUE)
  endif()
  gtest_discover_tests(${T_NAME} DISCOVERY_MODE PRE_TEST
    PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "${labels}" RUN_SERIAL ${serial})
endfunction()
# The unit-test binaries that link no DDS (label "unit-nodds"), and nothing else: what
# `tools/test-debug --unit` builds and runs.
add_custom_target(mnemo_unit_tests)

mnemo_add_test(NAME core_test LABELS unit
  SOURCES core/config_test.cc core/counters_test.cc core/subprocess_test.cc core/domain_lease_test.cc core/ownership_test.cc
    core/paths_test.cc core/entity_state_test.cc core/heap_test.cc core/policy_versions_test.cc
  LIBS mnemo::core mnemo::service)
mnemo_add_test(NAME dds_test LABELS dds
  SOURCES dds/endpoint_test.cc dds/idl_test.cc dds/health_test.cc dds/participant_test.cc dds/ros2_naming_test.cc
  LIBS mnemo::dds mnemo::service mnemo::idl mnemo::ros2_names)
find_package(SQLite3 REQUIRED)
mnemo_add_test(NAME system_test LABELS system TIMEOUT 300
  SOURCES system/cli_test.cc system/transport_bench_test.cc system/hostile_test.cc system/tools_test.cc system/deploy_test.cc
  LIBS mnemo::dds mnemo::idl mnemo::world mnemo::world_msg mnemo::memory_core nlohmann_json::nlohmann_json SQLite::SQLite3
    opencv_core opencv_imgcodecs)
add_dependencies(system_test mnemo camera_source memory planner feedback trainer bare_participant cyclone_peer)
# The delivery test starts 100 processes back to back (one a second or faster): run beside the
# episode tests on 2 cores it starved them into planner wait timeouts (seen 2 times in about 12
# runs of Cli.TwoRunsOfTheSameSeedsAreIdenticalAndLoseNoFrame, each time beside it). Alone.
mnemo_add_test(NAME delivery_test LABELS system TIMEOUT 300 SERIAL
  SOURCES system/delivery_test.cc
  LIBS mnemo::dds)
add_dependencies(delivery_test camera_source send_action)

add_subdirectory(services)
add_subdirectory(fuzz)
mnemo_add_test(NAME record_test LABELS unit
  SOURCES record/idl_schema_test.cc record/mcap_test.cc
  LIBS mnemo::idl mnemo::mcap)
# ROS 2: message definitions, type hashes, schemas and mnemo_msgs (no DDS).
mnemo_add_test(NAME ros2_interfaces_test LABELS unit
  SOURCES ros2/interfaces_test.cc
  LIBS mnemo::ros2_names mnemo::idl)
mnemo_add_test(NAME ros2_test LABELS unit
  SOURCES ros2/rgbd_test.cc
  LIBS mnemo::ros2)
mnemo_add_test(NAME ros2_dds_test LABELS dds
  SOURCES ros2/mirrors_test.cc
  LIBS mnemo::ros2 mnemo::dds)
mnemo_add_test(NAME world_test LABELS unit
  SOURCES world/home_generator_test.cc world/grid_test.cc world/statistics_test.cc world/world_test.cc
    world/tasks_test.cc world/renderer_test.cc
  LIBS mnemo::world)
mnemo_add_test(NAME home_map_test LABELS unit
  SOURCES tools/home_map_test.cc
  LIBS mnemo::home_map mnemo::world)
mnemo_add_test(NAME planning_test LABELS unit
  SOURCES planning/object_search_test.cc planning/program_test.cc planning/task_planner_test.cc planning/step_model_test.cc
    planning/miss_model_test.cc planning/label_model_test.cc
    planning/step_gate_test.cc
  LIBS mnemo::planning mnemo::planner_core mnemo::world)

# A Fast DDS participant that is not mnemo's (no mnemo type, default QoS): the peer mnemo must not break.
# Another vendor's peer: Cyclone DDS with types its own idlc generates from idl/ (test-only).
enable_language(C)
find_package(CycloneDDS REQUIRED)
idlc_generate(TARGET cyclone_mnemo_types FILES ${MNEMO_IDL_DIR}/common.idl ${MNEMO_IDL_DIR}/health.idl ${MNEMO_IDL_DIR}/sensor.idl
  INCLUDES ${MNEMO_IDL_DIR} DEFAULT_EXTENSIBILITY final WARNINGS no-implicit-extensibility)
add_executable(cyclone_peer system/cyclone_peer.c)
target_link_libraries(cyclone_peer PRIVATE cyclone_mnemo_types CycloneDDS::ddsc)
# A ROS-2-layout peer: Cyclone DDS as rmw_cyclonedds uses it, with ROS 2's own type names and
# layouts: the standard messages' rmw IDL (idl/ros2/idl; sources and licences in
# idl/ros2/SOURCE.md) and mnemo_msgs as `mnemo ros2 msgs --dds-idl` writes it (generated, never
# hand-copied: the peer reads what a ROS 2 build of mnemo_msgs would). Cyclone's idlc compiles each
# file into <pkg>/msg/ (two packages have a Pose2D), as rmw's generated headers are laid out.
find_program(MNEMO_IDLC idlc REQUIRED)
set(ros2_peer_out ${CMAKE_CURRENT_BINARY_DIR}/ros2_peer_types)
set(ros2_peer_idl ${CMAKE_CURRENT_BINARY_DIR}/ros2_peer_idl)
file(GLOB ros2_std_idl RELATIVE ${MNEMO_ROS2_IDL_DIR} CONFIGURE_DEPENDS ${MNEMO_ROS2_IDL_DIR}/*/msg/*.idl)
set(ros2_peer_mnemo Time Counter Health Vector3 EntityRelation Entity MemoryState)
set(ros2_peer_mnemo_idl)
foreach(t IN LISTS ros2_peer_mnemo)
  list(APPEND ros2_peer_mnemo_idl ${ros2_peer_idl}/mnemo_msgs/msg/${t}.idl)
endforeach()
add_custom_command(OUTPUT ${ros2_peer_mnemo_idl}
  COMMAND $<TARGET_FILE:mnemo> ros2 msgs --dds-idl --out ${ros2_peer_idl}
  DEPENDS mnemo
  COMMENT "mnemo ros2 msgs --dds-idl: mnemo_msgs for the ROS-2-layout peer" VERBATIM)
set(ros2_peer_c)
foreach(rel IN LISTS ros2_std_idl)
  get_filename_component(dir ${rel} DIRECTORY)
  get_filename_component(name ${rel} NAME_WE)
  add_custom_command(OUTPUT ${ros2_peer_out}/${dir}/${name}.c ${ros2_peer_out}/${dir}/${name}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ros2_peer_out}/${dir}
    COMMAND ${MNEMO_IDLC} -l c -I ${MNEMO_ROS2_IDL_DIR} -o ${ros2_peer_out}/${dir} ${MNEMO_ROS2_IDL_DIR}/${rel}
    DEPENDS ${MNEMO_ROS2_IDL_DIR}/${rel} VERBATIM)
  list(APPEND ros2_peer_c ${ros2_peer_out}/${dir}/${name}.c)
endforeach()
foreach(t IN LISTS ros2_peer_mnemo)
  add_custom_command(OUTPUT ${ros2_peer_out}/mnemo_msgs/msg/${t}.c ${ros2_peer_out}/mnemo_msgs/msg/${t}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ros2_peer_out}/mnemo_msgs/msg
    COMMAND ${MNEMO_IDLC} -l c -I ${ros2_peer_idl} -o ${ros2_peer_out}/mnemo_msgs/msg ${ros2_peer_idl}/mnemo_msgs/msg/${t}.idl
    DEPENDS ${ros2_peer_idl}/mnemo_msgs/msg/${t}.idl VERBATIM)
  list(APPEND ros2_peer_c ${ros2_peer_out}/mnemo_msgs/msg/${t}.c)
endforeach()
add_library(cyclone_ros2_types STATIC ${ros2_peer_c})
target_include_directories(cyclone_ros2_types PUBLIC ${ros2_peer_out})
target_link_libraries(cyclone_ros2_types PUBLIC CycloneDDS::ddsc)
target_compile_options(cyclone_ros2_types PRIVATE -w)
add_executable(cyclone_ros2_peer system/cyclone_ros2_peer.cc)
target_link_libraries(cyclone_ros2_peer PRIVATE cyclone_ros2_types CycloneDDS::ddsc opencv_core opencv_imgcodecs
  nlohmann_json::nlohmann_json Eigen3::Eigen mnemo::warnings)
add_executable(bare_participant system/bare_participant.cc)
target_link_libraries(bare_participant PRIVATE fastrtps mnemo::warnings)

# A short-lived command writer for the delivery test (write, wait for the ack, exit).
add_executable(send_action system/send_action.cc)
target_link_libraries(send_action PRIVATE mnemo::dds mnemo::warnings)


# The fake OpenAI-compatible server (recorded replies and faults), as a library for unit tests and
# as a process for the system tests.
add_library(mnemo_fake_llm support/fake_llm.cc)
target_include_directories(mnemo_fake_llm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(mnemo_fake_llm PUBLIC nlohmann_json::nlohmann_json Threads::Threads PRIVATE PkgConfig::HTTPLIB)
add_executable(fake_llm_server support/fake_llm_server.cc)
target_link_libraries(fake_llm_server PRIVATE mnemo_fake_llm mnemo::core CLI11::CLI11 mnemo::warnings)
mnemo_add_test(NAME llm_test LABELS unit
  SOURCES llm/chat_client_test.cc llm/backends_test.cc
  LIBS mnemo::llm mnemo_fake_llm mnemo::planning mnemo::planner_core mnemo::memory_core)
mnemo_add_test(NAME model_backends_test LABELS system TIMEOUT 300
  SOURCES system/model_backends_test.cc
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(model_backends_test mnemo camera_source memory planner fake_llm_server)
# Alone (SERIAL): two network namespaces and their veth pair, and the stacks in them, are heavy
# neighbours. (Its one failure in a full parallel run, a planner that never authenticated with the
# robot's memory, was most likely Fast DDS 2.9.1's SecurityManager race; dds::OneMetatrafficChannel.)
mnemo_add_test(NAME netns_test LABELS system TIMEOUT 300 SERIAL
  SOURCES system/netns_test.cc
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(netns_test mnemo camera_source memory planner feedback trainer)
# DDS-Security: a keystore from tools/make-keystore, the secured stack, and intruders. It runs
# beside other tests: its stuck handshakes (about 1 run in 10 under load, alone or not) were Fast
# DDS 2.9.1's SecurityManager race, which dds::OneMetatrafficChannel avoids (0 in 87 under load).
mnemo_add_test(NAME security_test LABELS system TIMEOUT 300
  SOURCES system/security_test.cc
  LIBS mnemo::dds mnemo::idl nlohmann_json::nlohmann_json)
add_dependencies(security_test mnemo camera_source memory planner)
# The services' declared endpoints (<s>_topics.h, header-only) are what the keystore must match.
foreach(s camera_source memory planner feedback trainer detector)
  target_include_directories(security_test PRIVATE ${MNEMO_SOURCE_DIR}/services/${s})
endforeach()
# ROS 2 on the wire: the ROS-2-layout Cyclone peer against `mnemo run --ros2`, a ROS 2 camera into
# the memory, a rosbag2 recording in Foxglove's readers, op streams unchanged.
mnemo_add_test(NAME ros2_system_test LABELS system TIMEOUT 300
  SOURCES system/ros2_test.cc
  LIBS mnemo::ros2_names mnemo::dds nlohmann_json::nlohmann_json)
add_dependencies(ros2_system_test mnemo camera_source memory planner feedback trainer cyclone_ros2_peer)
# Real perception: the detector service and the memory on real RGB-D frames, through the processes.
mnemo_add_test(NAME perception_test LABELS system TIMEOUT 300
  SOURCES system/perception_test.cc
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(perception_test mnemo camera_source memory detector)
# The README and docs/ against the code (topic table, results table, paths, commands).
mnemo_add_test(NAME docs_test LABELS system
  SOURCES system/docs_test.cc
  LIBS mnemo::dds)
add_dependencies(docs_test mnemo)
# The installed mnemo (cmake --install to a prefix, run with the trees hidden) and the Debian
# package (cpack, dpkg-deb, lintian; dpkg -i / -r as root).
mnemo_add_test(NAME install_test LABELS system TIMEOUT 900
  SOURCES system/install_test.cc
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(install_test mnemo camera_source memory planner feedback trainer)
