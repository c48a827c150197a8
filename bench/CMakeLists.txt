# Google Benchmark programs (Debian libbenchmark-dev). Run them from the build folder, e.g.
#   build/bench/bench_text
find_package(benchmark REQUIRED)
file(GLOB TEACH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${TEACH_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE teach benchmark::benchmark)
  teach_reuse_pch(${name})
endforeach()
