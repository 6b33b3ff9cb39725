add_library(pd_link STATIC messages.proto codec.cpp sim_link.cpp clock_sync.cpp frame_codec.cpp)
protobuf_generate(TARGET pd_link LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/core/link)
target_include_directories(pd_link PUBLIC ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
target_link_libraries(pd_link PUBLIC protobuf::libprotobuf pd_geometry pd_drivers fmt::fmt)

# The network link (ZeroMQ with CURVE): only the programs and its tests link it, so pd-sim
# and the sites build without a network stack in the way.
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET GLOBAL libzmq)
add_library(pd_link_net STATIC zmq_link.cpp curve_keys.cpp)
target_link_libraries(pd_link_net PUBLIC pd_link PRIVATE PkgConfig::ZMQ pd_io)
