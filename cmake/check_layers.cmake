# The layer rule:
#   libraries  core < tasks < rl, storage < acting  may use only lower layers;
#   services   (one process each, and tools) may use libraries only, never
#              each other; idl/ (formats) uses none of ours.
# bench/ and tests/ sit on top and may use anything.
#
# Two checks of the same rule, each naming every file or target that breaks it:
#   includes  cmake -DROOT=<tree> -P cmake/check_layers.cmake
#             (at every build: target check_layers; and by ctest). Every
#             #include "..." and #include <...> of a library's or service's .h
#             and .cc: a quoted path is resolved against the including file's
#             directory first ("../learner/x.h", as the compiler does), then
#             against the tree's root; an angle-bracket path against the root.
#             A path whose first folder is one of the project's is checked.
#   links     include(cmake/check_layers.cmake) in a project, then
#             mtq_check_layer_links() at the end of the top-level
#             CMakeLists.txt: every target defined under a library's or
#             service's folder, its LINK_LIBRARIES and INTERFACE_LINK_LIBRARIES
#             that are targets of this project (aliases resolved, $<LINK_ONLY:>
#             and the like unwrapped), against the folder of the target linked.
# Either fails (FATAL_ERROR) after listing every violation.

# The rule, as variables in the caller's scope.
macro(_mtq_layer_rule)
  set(LIBRARIES core tasks rl storage acting)
  set(SERVICES actor replay_server learner discriminator_service single_life tools)
  set(ALLOWED_idl "")
  set(ALLOWED_core idl)
  set(ALLOWED_tasks core idl)
  set(ALLOWED_rl core tasks idl)
  set(ALLOWED_storage core tasks idl)
  set(ALLOWED_acting core tasks rl storage idl)
  foreach(_s ${SERVICES})
    set(ALLOWED_${_s} ${LIBRARIES} idl)
  endforeach()
  set(PROJECT_FOLDERS ${LIBRARIES} ${SERVICES} idl bench tests)
endmacro()

# rel: ${abs} relative to ${root}, or "" where ${abs} lies outside it.
function(_mtq_under_root root abs out)
  file(RELATIVE_PATH rel "${root}" "${abs}")
  if(rel MATCHES "^\\.\\./" OR rel STREQUAL ".." OR IS_ABSOLUTE "${rel}")
    set(rel "")
  endif()
  set(${out} "${rel}" PARENT_SCOPE)
endfunction()

# ---------------------------------------------------------------- includes ---
function(mtq_check_layer_includes root)
  _mtq_layer_rule()
  get_filename_component(root "${root}" ABSOLUTE)
  set(violations 0)
  foreach(folder ${LIBRARIES} ${SERVICES})
    file(GLOB_RECURSE sources "${root}/${folder}/*.h" "${root}/${folder}/*.cc")
    list(SORT sources)
    foreach(src ${sources})
      get_filename_component(dir "${src}" DIRECTORY)
      file(STRINGS "${src}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*(\"[^\"]+\"|<[^>]+>)")
      foreach(line ${includes})
        string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*(\"[^\"]+\"|<[^>]+>).*" "\\1" written
               "${line}")
        string(REGEX REPLACE "^[\"<](.*)[\">]$" "\\1" path "${written}")
        # Where it names, relative to the root ("" where outside the tree).
        set(rel "")
        if(written MATCHES "^\"")
          get_filename_component(local "${path}" ABSOLUTE BASE_DIR "${dir}")
          if(EXISTS "${local}" OR path MATCHES "^\\.\\.?/")
            _mtq_under_root("${root}" "${local}" rel)
          else()
            get_filename_component(abs "${path}" ABSOLUTE BASE_DIR "${root}")
            _mtq_under_root("${root}" "${abs}" rel)
          endif()
        else()
          get_filename_component(abs "${path}" ABSOLUTE BASE_DIR "${root}")
          _mtq_under_root("${root}" "${abs}" rel)
        endif()
        if(NOT rel MATCHES "/")
          continue()  # outside the tree, or a file at its top: not a layer's
        endif()
        string(REGEX MATCH "^[^/]+" top "${rel}")
        if(top STREQUAL folder)
          continue()
        endif()
        list(FIND PROJECT_FOLDERS "${top}" is_ours)
        if(is_ours EQUAL -1)
          continue()  # a system or third-party header
        endif()
        list(FIND ALLOWED_${folder} "${top}" ok)
        if(ok EQUAL -1)
          file(RELATIVE_PATH src_rel "${root}" "${src}")
          string(REPLACE ";" " " allowed "${ALLOWED_${folder}}")
          set(resolved "")
          if(NOT rel STREQUAL path)
            set(resolved "= ${rel}; ")
          endif()
          message("layer violation: ${src_rel} includes ${written} (${resolved}${folder}/ may include: ${allowed})")
          math(EXPR violations "${violations} + 1")
        endif()
      endforeach()
    endforeach()
  endforeach()
  if(violations GREATER 0)
    message(FATAL_ERROR "check_layers: ${violations} include(s) break the layer rule (cmake/check_layers.cmake)")
  endif()
endfunction()

# ------------------------------------------------------------------- links ---
function(_mtq_collect_targets dir out)
  get_property(targets DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    _mtq_collect_targets("${sub}" more)
    list(APPEND targets ${more})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

# The project folder a target was defined in ("" for none).
function(_mtq_target_folder target out)
  get_target_property(src_dir ${target} SOURCE_DIR)
  _mtq_under_root("${CMAKE_SOURCE_DIR}" "${src_dir}" rel)
  string(REGEX MATCH "^[^/]+" top "${rel}")
  set(${out} "${top}" PARENT_SCOPE)
endfunction()

function(mtq_check_layer_links)
  _mtq_layer_rule()
  _mtq_collect_targets("${CMAKE_SOURCE_DIR}" targets)
  set(violations 0)
  foreach(target ${targets})
    _mtq_target_folder(${target} folder)
    list(FIND LIBRARIES "${folder}" is_library)
    list(FIND SERVICES "${folder}" is_service)
    if(is_library EQUAL -1 AND is_service EQUAL -1 AND NOT folder STREQUAL "idl")
      continue()  # bench/, tests/, the top: anything goes
    endif()
    set(deps "")
    foreach(prop LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
      get_target_property(items ${target} ${prop})
      if(items)
        list(APPEND deps ${items})
      endif()
    endforeach()
    set(seen "")
    foreach(item ${deps})
      # $<LINK_ONLY:x>, $<$<CONFIG:Debug>:x> -> x; a target_link_libraries
      # from another directory leaves "::@(id)" markers.
      string(REGEX REPLACE "\\$<[^:>]*:" "" item "${item}")
      string(REPLACE ">" "" item "${item}")
      string(REGEX REPLACE "::@\\(.*\\)$" "" item "${item}")
      if(item STREQUAL "" OR NOT TARGET "${item}")
        continue()
      endif()
      get_target_property(aliased "${item}" ALIASED_TARGET)
      if(aliased)
        set(dep ${aliased})
      else()
        set(dep ${item})
      endif()
      get_target_property(imported ${dep} IMPORTED)
      if(imported)
        continue()  # a package's target (mujoco::mujoco, GTest::gtest ...)
      endif()
      list(FIND seen "${dep}" again)
      if(NOT again EQUAL -1)
        continue()
      endif()
      list(APPEND seen ${dep})
      _mtq_target_folder(${dep} dep_folder)
      if(dep_folder STREQUAL folder)
        continue()
      endif()
      list(FIND PROJECT_FOLDERS "${dep_folder}" is_ours)
      if(is_ours EQUAL -1)
        continue()
      endif()
      list(FIND ALLOWED_${folder} "${dep_folder}" ok)
      if(ok EQUAL -1)
        string(REPLACE ";" " " allowed "${ALLOWED_${folder}}")
        if(NOT item STREQUAL dep)
          set(dep "${item} (= ${dep})")
        endif()
        if(allowed STREQUAL "")
          set(allowed "none of ours")
        endif()
        message("layer violation: target ${target} (${folder}/) links ${dep} (${dep_folder}/) (${folder}/ may link: ${allowed})")
        math(EXPR violations "${violations} + 1")
      endif()
    endforeach()
  endforeach()
  if(violations GREATER 0)
    message(FATAL_ERROR "check_layers: ${violations} link(s) between targets break the layer rule (cmake/check_layers.cmake)")
  endif()
endfunction()

# -P: the include check over -DROOT=<tree>.
if(CMAKE_SCRIPT_MODE_FILE)
  if(NOT ROOT)
    message(FATAL_ERROR "check_layers: pass -DROOT=<source tree>")
  endif()
  mtq_check_layer_includes("${ROOT}")
endif()
