add_executable(mnemo mnemo/main.cc mnemo/bench_transport.cc mnemo/monitor.cc)
target_link_libraries(mnemo PRIVATE mnemo::dds mnemo::core CLI11::CLI11 nlohmann_json::nlohmann_json mnemo::warnings)
