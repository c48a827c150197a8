# teach.js + teach.wasm: the torch-free core's generation path built with emscripten (Debian's
# emscripten 3.1.6), single-threaded, with the WebAssembly SIMD128 kernels. A project of its own,
# configured with `emcmake cmake` by the main build (CMakeLists.txt: teach_wasm) into
# build/wasm; the layers generation needs (core to generate and io, cmake/layers.cmake, the same
# targets as the native build's) go into a static library, so that only what generation reaches
# is linked.
#   -DTEACH_SOURCE_DIR=<checkout> -DTEACH_NLOHMANN_DIR=<dir holding nlohmann/> -DTEACH_TINYGLTF_HEADER=<tiny_gltf.h>
cmake_minimum_required(VERSION 3.25)
project(teach_wasm LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3")
set(S ${TEACH_SOURCE_DIR}/src)

# The two header-only libraries, through a folder of their own (not all of /usr/include, whose
# C library headers would shadow emscripten's).
set(sysinc ${CMAKE_BINARY_DIR}/sysinc)
file(MAKE_DIRECTORY ${sysinc})
file(CREATE_LINK ${TEACH_NLOHMANN_DIR}/nlohmann ${sysinc}/nlohmann SYMBOLIC)
file(CREATE_LINK ${TEACH_TINYGLTF_HEADER} ${sysinc}/tiny_gltf.h SYMBOLIC)

set(embedded "")
foreach(asset io/viewer/viewer.css:kViewerCss io/viewer/viewer.js:kViewerJs)
  string(REPLACE ":" ";" parts ${asset})
  list(GET parts 0 file)
  list(GET parts 1 name)
  string(MAKE_C_IDENTIFIER ${file} stem)
  set(out ${CMAKE_BINARY_DIR}/generated/${stem}.cpp)
  add_custom_command(OUTPUT ${out}
                     COMMAND ${CMAKE_COMMAND} -DINPUT=${S}/teach/${file} -DOUTPUT=${out} -DNAME=${name} -DNAMESPACE=teach::io
                             -DHEADER=teach/io/viewer_assets.h -P ${TEACH_SOURCE_DIR}/cmake/embed_text.cmake
                     DEPENDS ${S}/teach/${file} ${TEACH_SOURCE_DIR}/cmake/embed_text.cmake)
  list(APPEND embedded ${out})
endforeach()

# The layers generation needs (cmake/layers.cmake), the same targets as the native build's, with
# emscripten's flags.
set(TEACH_SOURCE_ROOT ${TEACH_SOURCE_DIR})
include(${TEACH_SOURCE_DIR}/cmake/layers.cmake)
set(exceptions -fexceptions)
add_library(wasm_flags INTERFACE)
target_include_directories(wasm_flags SYSTEM INTERFACE ${sysinc})
# tinygltf without its image codecs (GLB writing uses no images).
target_compile_definitions(wasm_flags INTERFACE TEACH_TEXT_NO_ICU=1 TEACH_KERNELS_WASM=1 TEACH_VERSION="${TEACH_VERSION}"
                                                TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE)
target_compile_options(wasm_flags INTERFACE ${exceptions} -include ${S}/wasm/compat.h)
foreach(layer core runtime geometry body features formats infer render io text generate)
  if(layer STREQUAL "infer")
    teach_layer(infer EXCLUDE "kernels_isa\\.cpp$")
  elseif(layer STREQUAL "text")  # DistilBERT's WordPiece needs ICU; the site runs USE-Lite
    teach_layer(text EXCLUDE "(distilbert|wordpiece)\\.cpp$")
  elseif(layer STREQUAL "io")
    teach_layer(io SOURCES ${embedded})
  elseif(layer STREQUAL "render")  # the browser has no ffmpeg to run
    teach_layer(render EXCLUDE "ffmpeg_pipe\\.cpp$")
  else()
    teach_layer(${layer})
  endif()
  target_link_libraries(teach_layer_${layer} PUBLIC wasm_flags)
endforeach()
teach_layer_objects(layer_objects)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/layers/all/teach)
foreach(layer core runtime geometry body features formats infer render io text generate)
  if(NOT EXISTS ${CMAKE_BINARY_DIR}/layers/all/teach/${layer})
    file(CREATE_LINK ${S}/teach/${layer} ${CMAKE_BINARY_DIR}/layers/all/teach/${layer} SYMBOLIC)
  endif()
endforeach()

# The kernels twice: the portable table and the SIMD128 one (teach/infer/kernels.h picks the
# latter first).
foreach(isa generic wasm)
  add_library(kernels_${isa} OBJECT ${S}/teach/infer/kernels_isa.cpp)
  target_include_directories(kernels_${isa} PRIVATE ${S} ${TEACH_SOURCE_DIR}/include)
  target_compile_definitions(kernels_${isa} PRIVATE TEACH_ISA_NAME=${isa})
endforeach()
target_compile_options(kernels_wasm PRIVATE -msimd128)

add_library(teach_core STATIC ${layer_objects} ${S}/wasm/zip_stored.cpp ${S}/wasm/media_absent.cpp ${S}/wasm/tinygltf_impl.cpp
                              ${S}/plugins/gltf/glb_tinygltf.cpp $<TARGET_OBJECTS:kernels_generic>
                              $<TARGET_OBJECTS:kernels_wasm>)
add_executable(teach ${S}/wasm/teach_wasm.cpp)
target_link_libraries(teach PRIVATE teach_core)
foreach(t teach_core teach)
  # The front end (teach_wasm.cpp) and the pieces linked in place of plugins see every layer
  # built here (src/wasm is above them) and the public headers.
  target_include_directories(${t} PRIVATE ${S} ${CMAKE_BINARY_DIR}/layers/all ${TEACH_SOURCE_DIR}/include)
  target_link_libraries(${t} PRIVATE wasm_flags)
endforeach()
target_compile_options(kernels_generic PRIVATE ${exceptions})
target_compile_options(kernels_wasm PRIVATE ${exceptions})
target_link_options(teach PRIVATE ${exceptions} -sMODULARIZE=1 -sEXPORT_NAME=createTeachCore -sALLOW_MEMORY_GROWTH=1
                    -sINITIAL_MEMORY=67108864 -sFORCE_FILESYSTEM=1
                    -sEXPORTED_FUNCTIONS=_malloc,_free -sEXPORTED_RUNTIME_METHODS=FS,ENV,ccall,UTF8ToString
                    --extern-post-js ${S}/wasm/api.js)
set_target_properties(teach PROPERTIES SUFFIX ".js" LINK_DEPENDS ${S}/wasm/api.js)

# teach_wasm_tests (with -DTEACH_GTEST_SRC=<googletest source folder>, Debian's libgtest-dev:
# /usr/src/googletest/googletest): the native kernel tests (tests/infer) compiled for WebAssembly
# and run under node by ctest web.kernels: the SIMD128 table against double references and
# against the generic table, as natively for AVX2 / AVX-512.
if(TEACH_GTEST_SRC)
  add_library(wasm_gtest STATIC ${TEACH_GTEST_SRC}/src/gtest-all.cc ${TEACH_GTEST_SRC}/src/gtest_main.cc)
  target_include_directories(wasm_gtest SYSTEM PUBLIC ${TEACH_GTEST_SRC}/include PRIVATE ${TEACH_GTEST_SRC})
  target_compile_definitions(wasm_gtest PUBLIC GTEST_HAS_PTHREAD=0)
  target_compile_options(wasm_gtest PRIVATE -O1)
  add_executable(teach_wasm_tests ${TEACH_SOURCE_DIR}/tests/infer/test_kernels.cpp ${TEACH_SOURCE_DIR}/tests/infer/test_attention.cpp)
  target_include_directories(teach_wasm_tests PRIVATE ${S} ${TEACH_SOURCE_DIR}/include)
  target_include_directories(teach_wasm_tests SYSTEM PRIVATE ${sysinc})
  target_compile_definitions(teach_wasm_tests PRIVATE TEACH_KERNELS_WASM=1)
  target_compile_options(teach_wasm_tests PRIVATE ${exceptions} -include ${S}/wasm/compat.h)
  target_link_libraries(teach_wasm_tests PRIVATE teach_core wasm_gtest)
  target_link_options(teach_wasm_tests PRIVATE ${exceptions} -sWASM_ASYNC_COMPILATION=0 -sEXIT_RUNTIME=1
                      -sALLOW_MEMORY_GROWTH=1)
endif()
