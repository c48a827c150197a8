# The layers of libteach (docs/ARCHITECTURE.md), bottom first. Each is an object library of its
# folder src/teach/<layer>, linked only to the layers it may use, and each sees the headers of
# exactly those layers: its include path is a tree of its own (build/layers/<layer>/teach/<dep>,
# links to src/teach/<dep>), so an include of a higher layer does not compile. Both builds
# (the native one and the WebAssembly one, src/wasm) define their layers here.
#
#   teach_layer(NAME DEPS dep... [SOURCES extra.cpp...] [EXCLUDE regex])
# defines teach_layer_NAME; TEACH_LAYER_TARGETS lists them in order.

# Layer -> the layers directly below it that it includes (the rest it reaches through them).
set(TEACH_LAYER_ORDER core runtime geometry body features formats infer render io text data generate eval prepare api
                      serve web)
set(TEACH_LAYER_USES_core "")
set(TEACH_LAYER_USES_runtime "")
set(TEACH_LAYER_USES_geometry core)
set(TEACH_LAYER_USES_body core geometry)
set(TEACH_LAYER_USES_features core geometry body)
set(TEACH_LAYER_USES_formats core)
set(TEACH_LAYER_USES_infer core formats)
set(TEACH_LAYER_USES_io core body formats render)
set(TEACH_LAYER_USES_render core body)
set(TEACH_LAYER_USES_text core formats infer)
set(TEACH_LAYER_USES_data core geometry body features formats text)
set(TEACH_LAYER_USES_generate core runtime geometry body features formats infer text)
set(TEACH_LAYER_USES_eval core runtime body formats text data generate)
set(TEACH_LAYER_USES_prepare core geometry body features formats text data)
set(TEACH_LAYER_USES_api core runtime body formats infer io text generate)
set(TEACH_LAYER_USES_serve core formats api)
set(TEACH_LAYER_USES_web core formats io text serve)

set(TEACH_LAYER_TARGETS "")

# The layers a layer may include: itself and, transitively, what it uses.
function(teach_layer_closure layer out)
  set(todo ${layer})
  set(seen "")
  while(todo)
    list(POP_FRONT todo l)
    if(l IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${l})
    list(APPEND todo ${TEACH_LAYER_USES_${l}})
  endwhile()
  set(${out} ${seen} PARENT_SCOPE)
endfunction()

function(teach_layer name)
  cmake_parse_arguments(L "" "EXCLUDE" "SOURCES" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${TEACH_SOURCE_ROOT}/src/teach/${name}/*.cpp)
  if(L_EXCLUDE)
    list(FILTER srcs EXCLUDE REGEX "${L_EXCLUDE}")
  endif()
  add_library(teach_layer_${name} OBJECT ${srcs} ${L_SOURCES})
  set_target_properties(teach_layer_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(teach_layer_${name} PRIVATE ${TEACH_STRICT_WARNINGS})
  # Its include tree: links to its own folder and to every layer below that it may reach.
  set(tree ${CMAKE_BINARY_DIR}/layers/${name})
  file(MAKE_DIRECTORY ${tree}/teach)
  teach_layer_closure(${name} reach)
  foreach(l ${reach})
    if(NOT EXISTS ${tree}/teach/${l})
      file(CREATE_LINK ${TEACH_SOURCE_ROOT}/src/teach/${l} ${tree}/teach/${l} SYMBOLIC)
    endif()
  endforeach()
  # The public headers (include/teach) are everyone's: the library uses their value types too.
  target_include_directories(teach_layer_${name} PRIVATE ${tree} ${TEACH_SOURCE_ROOT}/include)
  foreach(dep ${TEACH_LAYER_USES_${name}})
    if(NOT TARGET teach_layer_${dep})
      message(FATAL_ERROR "layer ${name} uses ${dep}, which is not defined below it")
    endif()
    # Usage requirements only (definitions, external libraries); headers come from the tree.
    target_link_libraries(teach_layer_${name} PUBLIC teach_layer_${dep})
  endforeach()
  list(APPEND TEACH_LAYER_TARGETS teach_layer_${name})
  set(TEACH_LAYER_TARGETS ${TEACH_LAYER_TARGETS} PARENT_SCOPE)
endfunction()

# The objects of every layer defined, for one library.
function(teach_layer_objects out)
  set(objs "")
  foreach(t ${TEACH_LAYER_TARGETS})
    list(APPEND objs $<TARGET_OBJECTS:${t}>)
  endforeach()
  set(${out} ${objs} PARENT_SCOPE)
endfunction()
