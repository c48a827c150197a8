# libFuzzer targets, one per parser (scripts/fuzz.sh builds and runs them). Configure with
# clang and -DTEACH_FUZZ=ON -DTEACH_TORCH=OFF -DTEACH_PLUGINS=OFF (one instrumented binary); the whole tree, the teach library included, is
# then compiled with -fsanitize=fuzzer-no-link,address,undefined and each target links libFuzzer.
set(TEACH_FUZZ_TARGETS bvh npy npz babel dataset tfjs_manifest checkpoint_header prompts safetensors serve_request)
foreach(t ${TEACH_FUZZ_TARGETS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${t}.cpp)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE teach teach_checkpoint_header)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
# Writes the seeds that come from the repo's own writers (dataset, BABEL fixture, model file...).
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE teach teach_fixtures)
