add_library(pd_link STATIC messages.proto codec.cpp sim_link.cpp)
protobuf_generate(TARGET pd_link LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/core/link)
target_include_directories(pd_link PUBLIC ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
target_link_libraries(pd_link PUBLIC protobuf::libprotobuf pd_geometry pd_drivers fmt::fmt)
