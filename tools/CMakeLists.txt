add_executable(mnemo mnemo/main.cc mnemo/bench_transport.cc mnemo/monitor.cc mnemo/draw.cc)
target_link_libraries(mnemo PRIVATE mnemo::dds mnemo::core mnemo::world CLI11::CLI11 nlohmann_json::nlohmann_json
  opencv_core opencv_imgproc opencv_imgcodecs mnemo::warnings)
