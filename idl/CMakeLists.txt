# Wire types (DDS, fastddsgen) and disk formats (Protobuf, protoc), generated
# into the build tree at build time; nothing generated is kept in git.

# --- Protobuf: configs, checkpoints, datasets, network parameters, state files ----------
set(MTQ_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/config.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/nn.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/dataset.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/state.proto
)
set(MTQ_PROTO_SOURCES)
foreach(proto ${MTQ_PROTOS})
  get_filename_component(name ${proto} NAME_WE)
  set(out ${CMAKE_BINARY_DIR}/idl/${name}.pb.cc ${CMAKE_BINARY_DIR}/idl/${name}.pb.h)
  add_custom_command(
    OUTPUT ${out}
    COMMAND protobuf::protoc -I ${CMAKE_SOURCE_DIR} --cpp_out=${CMAKE_BINARY_DIR} ${proto}
    DEPENDS ${proto} protobuf::protoc
    COMMENT "protoc ${name}.proto"
    VERBATIM)
  list(APPEND MTQ_PROTO_SOURCES ${CMAKE_BINARY_DIR}/idl/${name}.pb.cc)
endforeach()
add_library(mtq_proto STATIC ${MTQ_PROTO_SOURCES})
target_link_libraries(mtq_proto PUBLIC protobuf::libprotobuf)
target_include_directories(mtq_proto PUBLIC ${CMAKE_BINARY_DIR})
set_target_properties(mtq_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# --- DDS topic types --------------------------------------------------------
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(MTQ_IDLS mtq_wire)
set(MTQ_IDL_OUT ${CMAKE_BINARY_DIR}/idl)
set(MTQ_IDL_SOURCES)
foreach(idl ${MTQ_IDLS})
  set(out ${MTQ_IDL_OUT}/${idl}.cxx ${MTQ_IDL_OUT}/${idl}PubSubTypes.cxx
          ${MTQ_IDL_OUT}/${idl}.h ${MTQ_IDL_OUT}/${idl}PubSubTypes.h)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MTQ_IDL_OUT}
    COMMAND ${FASTDDSGEN} -replace -d ${MTQ_IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/${idl}.idl
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${idl}.idl
    COMMENT "fastddsgen ${idl}.idl"
    VERBATIM)
  list(APPEND MTQ_IDL_SOURCES ${MTQ_IDL_OUT}/${idl}.cxx ${MTQ_IDL_OUT}/${idl}PubSubTypes.cxx)
endforeach()
add_library(mtq_wire STATIC ${MTQ_IDL_SOURCES})
target_include_directories(mtq_wire PUBLIC ${CMAKE_BINARY_DIR})
target_link_libraries(mtq_wire PUBLIC fastcdr fastrtps)
set_target_properties(mtq_wire PROPERTIES POSITION_INDEPENDENT_CODE ON)
