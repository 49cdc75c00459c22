# Protobuf: configs (text format) and stored records.
# Lives here so that protoc runs with -I idl/proto and files include "mnemo/config/x.pb.h".
set(MNEMO_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR})
file(GLOB MNEMO_PROTO_FILES CONFIGURE_DEPENDS ${MNEMO_PROTO_DIR}/mnemo/*/*.proto)
add_library(mnemo_proto ${MNEMO_PROTO_FILES})
add_library(mnemo::proto ALIAS mnemo_proto)
set(MNEMO_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
protobuf_generate(TARGET mnemo_proto LANGUAGE cpp IMPORT_DIRS ${MNEMO_PROTO_DIR}
  PROTOC_OUT_DIR ${MNEMO_PROTO_OUT})
target_include_directories(mnemo_proto PUBLIC ${MNEMO_PROTO_OUT})
target_link_libraries(mnemo_proto PUBLIC protobuf::libprotobuf)
target_compile_options(mnemo_proto PRIVATE -w)
