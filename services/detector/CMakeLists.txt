# detector_core: plain C++ (no DDS): the model backends (a Node.js CenterNet runner, OpenCV DNN
# ONNX), labels as household types, masks from depth.
add_library(detector_core detector.cc labels.cc depth_mask.cc centernet_detector.cc onnx_detector.cc detector_service.cc
  detector_config.cc)
add_library(mnemo::detector_core ALIAS detector_core)
target_include_directories(detector_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(detector_core PUBLIC mnemo::core mnemo::proto PRIVATE opencv_core opencv_imgproc opencv_dnn
  nlohmann_json::nlohmann_json mnemo::warnings)

add_executable(detector main.cc detector_node.cc)
target_link_libraries(detector PRIVATE detector_core mnemo::service mnemo::dds mnemo::warnings)

# Installed under lib/mnemo/: the CLI starts it (core/paths.h), users rarely do.
install(TARGETS detector RUNTIME DESTINATION ${MNEMO_INSTALL_SERVICEDIR})
