# The layer rule, checked at every build (target check_layers) and by ctest:
#   libraries  core < tasks < rl, storage < acting  may include only lower layers;
#   services   (one process each, and tools) may include libraries only,
#              never each other.
# bench/ and tests/ sit on top and may include anything.
#   cmake -DROOT=<tree> -P cmake/check_layers.cmake
# Exits non-zero, naming every file and include that breaks the rule.
if(NOT ROOT)
  message(FATAL_ERROR "check_layers: pass -DROOT=<source tree>")
endif()

set(LIBRARIES core tasks rl storage acting)
set(SERVICES actor replay_server learner discriminator_service single_life tools)
set(ALLOWED_core idl)
set(ALLOWED_tasks core idl)
set(ALLOWED_rl core tasks idl)
set(ALLOWED_storage core tasks idl)
set(ALLOWED_acting core tasks rl storage idl)
foreach(s ${SERVICES})
  set(ALLOWED_${s} ${LIBRARIES} idl)
endforeach()
set(PROJECT_FOLDERS ${LIBRARIES} ${SERVICES} idl bench tests)

set(violations 0)
foreach(folder ${LIBRARIES} ${SERVICES})
  file(GLOB_RECURSE sources "${ROOT}/${folder}/*.h" "${ROOT}/${folder}/*.cc")
  foreach(src ${sources})
    file(STRINGS "${src}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"[^\"]+\"")
    foreach(line ${includes})
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]+)\".*" "\\1" path "${line}")
      string(REGEX MATCH "^[^/]+" top "${path}")
      if(NOT path MATCHES "/" OR top STREQUAL folder)
        continue()
      endif()
      list(FIND PROJECT_FOLDERS "${top}" is_ours)
      if(is_ours EQUAL -1)
        continue()  # a system header written with quotes
      endif()
      list(FIND ALLOWED_${folder} "${top}" ok)
      if(ok EQUAL -1)
        file(RELATIVE_PATH rel "${ROOT}" "${src}")
        string(REPLACE ";" " " allowed "${ALLOWED_${folder}}")
        message("layer violation: ${rel} includes \"${path}\" (${folder}/ may include: ${allowed})")
        math(EXPR violations "${violations} + 1")
      endif()
    endforeach()
  endforeach()
endforeach()

if(violations GREATER 0)
  message(FATAL_ERROR "check_layers: ${violations} include(s) break the layer rule (cmake/check_layers.cmake)")
endif()
