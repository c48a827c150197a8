cmake_minimum_required(VERSION 3.25)
project(teach VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1")

option(TEACH_BUILD_TESTS "Build the test suite" ON)
option(TEACH_TORCH "Build the torch parts (library, CLI); OFF builds only teach_core" ON)

find_package(nlohmann_json REQUIRED)
# Debian's libzip CMake config wants the zipcmp tools installed; pkg-config does not.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)  # video frames (src/teach/render)
find_package(CLI11 REQUIRED)
find_package(TinyGLTF REQUIRED)  # Debian's libtinygltf (a shared library: TinyGLTF::TinyGLTF)

# ---- teach_core: everything that does not need torch (parsers, file formats, text, data).
# Kept separate so that sanitizer and fuzz builds do not pay for torch.
file(GLOB_RECURSE TEACH_CORE_SOURCES CONFIGURE_DEPENDS
  src/teach/core/*.cpp src/teach/data/*.cpp src/teach/io/*.cpp src/teach/render/*.cpp src/teach/eval/*.cpp
  src/teach/formats/*.cpp)  # formats: torch-free parsers of files the torch half reads
# The evaluation driver generates motions (torch); the metrics themselves are plain C++.
list(FILTER TEACH_CORE_SOURCES EXCLUDE REGEX "src/teach/eval/evaluator\\.cpp$")
add_library(teach_core STATIC ${TEACH_CORE_SOURCES})
target_include_directories(teach_core PUBLIC src)
target_link_libraries(teach_core PUBLIC nlohmann_json::nlohmann_json PkgConfig::LIBZIP TinyGLTF::TinyGLTF)
target_link_libraries(teach_core PUBLIC PkgConfig::CAIRO)
target_compile_definitions(teach_core PUBLIC TEACH_VERSION="${PROJECT_VERSION}")
target_compile_options(teach_core PRIVATE -Wall -Wextra)
set_target_properties(teach_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(TEACH_TORCH)
  find_package(Torch REQUIRED)
  find_package(ICU REQUIRED COMPONENTS uc)  # NFKC normalization in the text tokenizer
  # ---- teach: the torch half of the library (geometry, body, features, model, ...).
  file(GLOB_RECURSE TEACH_TORCH_SOURCES CONFIGURE_DEPENDS
    src/teach/geometry/*.cpp src/teach/body/*.cpp src/teach/features/*.cpp
    src/teach/text/*.cpp src/teach/runtime/*.cpp src/teach/prepare/*.cpp
    src/teach/model/*.cpp src/teach/train/*.cpp src/teach/generate/*.cpp
    src/teach/eval/evaluator.cpp)
  add_library(teach STATIC ${TEACH_TORCH_SOURCES})
  target_link_libraries(teach PUBLIC teach_core ${TORCH_LIBRARIES} dl)
  target_link_libraries(teach PRIVATE ICU::uc)
  target_compile_options(teach PRIVATE -Wall -Wextra)
  set_target_properties(teach PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # One precompiled torch header serves every torch translation unit (~20 s saved per file).
  target_precompile_headers(teach PRIVATE <torch/torch.h>)
  # Executables reuse it; the PCH was built with -fPIC, so they must compile with it too.
  function(teach_reuse_pch target)
    target_precompile_headers(${target} REUSE_FROM teach)
    target_compile_options(${target} PRIVATE -fPIC)
  endfunction()

  file(GLOB TEACH_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
  add_executable(teach_cli ${TEACH_CLI_SOURCES})
  set_target_properties(teach_cli PROPERTIES OUTPUT_NAME teach)
  target_link_libraries(teach_cli PRIVATE teach CLI11::CLI11)
  target_include_directories(teach_cli PRIVATE src)
  target_compile_definitions(teach_cli PRIVATE TEACH_DATA_DIR="${CMAKE_SOURCE_DIR}/data" TEACH_MODELS_DIR="${CMAKE_SOURCE_DIR}/models")
  teach_reuse_pch(teach_cli)
endif()

if(TEACH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# libFuzzer targets (clang; scripts/fuzz.sh).
option(TEACH_FUZZ "Build the libFuzzer targets in fuzz/ (clang, TEACH_TORCH=OFF)" OFF)
if(TEACH_FUZZ)
  add_subdirectory(fuzz)
endif()

option(TEACH_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
if(TEACH_BUILD_BENCH AND TEACH_TORCH)
  add_subdirectory(bench)
endif()
