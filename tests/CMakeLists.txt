find_package(GTest REQUIRED)
include(GoogleTest)

# Extra compile options of the test programs: the sanitizer build (scripts/sanitize.sh) builds
# them at -O0, the library it tests staying at -O1.
set(TEACH_TEST_COMPILE_OPTIONS "" CACHE STRING "Extra compile options of the test programs")
add_compile_options(${TEACH_TEST_COMPILE_OPTIONS})

# Paths the tests need: the shared corpus (read in place, never copied) and the
# system interpreter that owns Debian's python3-numpy / python3-torch.
set(TEACH_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "shared/ folder beside the repo")
set(TEACH_SYSTEM_PYTHON "/usr/bin/python3" CACHE FILEPATH "Debian's system python3")
set(TEST_DEFS
  TEACH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  TEACH_SHARED_DIR="${TEACH_SHARED_DIR}"
  TEACH_SYSTEM_PYTHON="${TEACH_SYSTEM_PYTHON}")

# Helpers shared by every test program (paths, temp dirs, fixtures); no torch.
add_library(teach_test_support STATIC support/test_util.cpp support/model_fixture.cpp)
target_link_libraries(teach_test_support PUBLIC teach teach_fixtures GTest::gtest)
target_compile_definitions(teach_test_support PUBLIC ${TEST_DEFS})
target_include_directories(teach_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support ${CMAKE_CURRENT_SOURCE_DIR})
teach_needs_plugins(teach_test_support)

# Tests of the torch-free library, one program per module folder (the sanitizer job runs all).
set(TEACH_CORE_TEST_DIRS core geometry body features data text infer formats generate eval render io api serve web)
foreach(dir ${TEACH_CORE_TEST_DIRS})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(srcs)
    add_executable(teach_tests_${dir} ${srcs})
    target_compile_options(teach_tests_${dir} PRIVATE ${TEACH_STRICT_WARNINGS})
    target_link_libraries(teach_tests_${dir} PRIVATE teach_test_support teach_checkpoint_header GTest::gtest_main)
    gtest_discover_tests(teach_tests_${dir} DISCOVERY_TIMEOUT 60)
  endif()
endforeach()
# The export tests read what they wrote with the libraries themselves: PNG frames with cairo,
# GLB files with tinygltf (independent of the plugins that wrote them).
target_link_libraries(teach_tests_io PRIVATE PkgConfig::CAIRO TinyGLTF::TinyGLTF)
# Writes a large file slowly through the atomic writer, for the SIGKILL test below.
add_executable(atomic_write_helper cli/atomic_write_helper.cpp)
target_link_libraries(atomic_write_helper PRIVATE teach)
teach_needs_plugins(atomic_write_helper)

# The Python module under Debian's system python3 (pytest), and the Blender add-on in headless
# Blender, both against the same build's teach executable and module.
if(TEACH_PYTHON)
  add_test(NAME python.module COMMAND ${TEACH_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.module PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;TEACH_CLI=$<TARGET_FILE:teach_cli>")
  add_test(NAME python.wheel COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/wheel_test.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(python.wheel PROPERTIES TIMEOUT 300)
  add_test(NAME blender.addon COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender/run.sh ${CMAKE_BINARY_DIR}/teach_blender.zip)
  set_tests_properties(blender.addon PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python" TIMEOUT 300)
endif()

# The HTML viewer's JavaScript, linted with the pinned ESLint.
add_test(NAME viewer.lint COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/io/lint_viewer.sh)

# Every C/C++ source formatted as .clang-format says.
add_test(NAME format.check COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check_format.sh)

# The C API's example program, run as a test.
add_test(NAME c_api.example COMMAND teach_c_example "${CMAKE_SOURCE_DIR}/models/teach/model.safetensors")
set_tests_properties(c_api.example PROPERTIES PASS_REGULAR_EXPRESSION "c example: ok")

# End-to-end tests through the CLI binary.
add_test(NAME cli.version COMMAND teach_cli --version)
set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "teach [0-9]+\\.[0-9]+.*kernels: .*threads")
# Library names only: ldd's load addresses are hex and may contain "c10".
add_test(NAME cli.no_libtorch COMMAND bash -c "! ldd $<TARGET_FILE:teach_cli> | awk '{print $1}' | grep -E 'torch|c10'")
add_test(NAME cli.help COMMAND teach_cli --help)
add_test(NAME cli.unknown_subcommand COMMAND teach_cli frobnicate)
set_tests_properties(cli.unknown_subcommand PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.babel_pairs_val COMMAND teach_cli babel-pairs "${TEACH_SHARED_DIR}/data/babel/babel-teach_val.json")
set_tests_properties(cli.babel_pairs_val PROPERTIES PASS_REGULAR_EXPRESSION "\"pairs_eval\":5720[,}]")
add_test(NAME cli.babel_pairs_missing_file COMMAND teach_cli babel-pairs "${CMAKE_CURRENT_BINARY_DIR}/no-such-babel.json")
set_tests_properties(cli.babel_pairs_missing_file PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.babel_pairs_missing_amass_dir COMMAND teach_cli babel-pairs "${TEACH_SHARED_DIR}/data/babel/babel-teach_val.json" --amass "${CMAKE_CURRENT_BINARY_DIR}/no-such-amass")
set_tests_properties(cli.babel_pairs_missing_amass_dir PROPERTIES WILL_FAIL TRUE)
# teach render: a numpy-written result npz to MP4, GIF and HTML (ffprobe checks), bad inputs.
add_test(NAME cli.render COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/render_e2e.sh $<TARGET_FILE:teach_cli> ${TEACH_SYSTEM_PYTHON})
set_tests_properties(cli.render PROPERTIES PASS_REGULAR_EXPRESSION "render e2e ok")
add_test(NAME cli.render_missing_file COMMAND teach_cli render "${CMAKE_CURRENT_BINARY_DIR}/no-such-result.npz")
set_tests_properties(cli.render_missing_file PROPERTIES WILL_FAIL TRUE)
# teach generate with the shipped model: outputs, numpy reads them, bad inputs fail cleanly.
add_test(NAME cli.generate_e2e COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/generate_e2e.sh $<TARGET_FILE:teach_cli>)
set_tests_properties(cli.generate_e2e PROPERTIES PASS_REGULAR_EXPRESSION "generate end to end: ok")
# teach eval with the shipped models: tables, JSON, thread-count independence, bad inputs.
add_test(NAME cli.eval_e2e COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/eval_e2e.sh $<TARGET_FILE:teach_cli> ${TEACH_SHARED_DIR} ${CMAKE_SOURCE_DIR}/models)
set_tests_properties(cli.eval_e2e PROPERTIES PASS_REGULAR_EXPRESSION "eval end to end: ok")
# The malformed-input table of every subcommand: exit code, one "teach: error:" line, no output left.
add_test(NAME cli.bad_inputs COMMAND bash ${CMAKE_SOURCE_DIR}/tests/bad_inputs/run.sh $<TARGET_FILE:teach_cli>
                                     ${TEACH_SHARED_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.bad_inputs PROPERTIES PASS_REGULAR_EXPRESSION "bad inputs: [0-9]+ cases, all ok")
# /dev/zero, a FIFO, a sparse 4 GiB file and 300 MB of random bytes for every command that reads
# a file: one error line each, within 2 s and 200 MB (teach/core/input_file.h).
add_test(NAME cli.bounded_reads COMMAND bash ${CMAKE_SOURCE_DIR}/tests/bad_inputs/bounded_reads.sh
                                        $<TARGET_FILE:teach_cli> ${TEACH_SHARED_DIR} ${CMAKE_SOURCE_DIR})
# Alone: its 2 s bound includes LibTorch's start-up for the teach-train commands.
set_tests_properties(cli.bounded_reads PROPERTIES PASS_REGULAR_EXPRESSION "bounded reads: [0-9]+ runs, all ok" RUN_SERIAL TRUE)
if(CMAKE_CXX_FLAGS MATCHES "sanitize")
  # ASan's shadow memory and slower code: the same runs, looser bounds.
  set_tests_properties(cli.bounded_reads PROPERTIES ENVIRONMENT "BOUNDED_READS_LIMITS=8 1500")
endif()
# teach serve over loopback: endpoints, formats (numpy, glTF validator, bytes equal to teach
# generate's), 48 malformed requests, a stalled client, overload, SIGTERM, token, CORS.
add_test(NAME serve.api COMMAND ${TEACH_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/serve/api_test.py
                                $<TARGET_FILE:teach_cli> ${CMAKE_SOURCE_DIR})
set_tests_properties(serve.api PROPERTIES PASS_REGULAR_EXPRESSION "serve api: ok" TIMEOUT 300)
# Live sessions over loopback: parts equal /v1/generate, npz parts, limits, expiry, errors, metrics.
add_test(NAME serve.sessions COMMAND ${TEACH_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/serve/session_test.py
                                     $<TARGET_FILE:teach_cli> ${CMAKE_SOURCE_DIR})
set_tests_properties(serve.sessions PROPERTIES PASS_REGULAR_EXPRESSION "serve sessions: ok" TIMEOUT 200)
# The web app in headless Chromium (puppeteer-core): type, drag, generate, play, scrub, download.
add_test(NAME serve.browser COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/serve/browser_test.sh $<TARGET_FILE:teach_cli>
                                    ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/serve_app.png)
set_tests_properties(serve.browser PROPERTIES PASS_REGULAR_EXPRESSION "serve browser: ok" TIMEOUT 200)
# teach in the browser (teach web-export, src/wasm): teach.wasm under node equals the native core
# (10 sequences: joints within 1e-3 m with f16 weights, 1e-5 m with f32; tokens of the 41 text
# test sentences), and the exported site in headless Chromium from a loopback static server.
if(TARGET teach_wasm)
  add_executable(web_reference cli/web_reference.cpp)
  target_link_libraries(web_reference PRIVATE teach)
  teach_needs_plugins(web_reference)
  add_test(NAME web.node COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/node_test.sh $<TARGET_FILE:teach_cli>
                                 $<TARGET_FILE:web_reference> ${CMAKE_SOURCE_DIR})
  set_tests_properties(web.node PROPERTIES PASS_REGULAR_EXPRESSION "web node: both precisions ok" TIMEOUT 300)
  # The kernel tests of tests/infer built for WebAssembly (build/wasm/teach_wasm_tests.js): the
  # SIMD128 table against double references and the generic table, under node.
  add_test(NAME web.kernels COMMAND node ${CMAKE_BINARY_DIR}/wasm/teach_wasm_tests.js)
  set_tests_properties(web.kernels PROPERTIES FAIL_REGULAR_EXPRESSION "FAILED"
                       PASS_REGULAR_EXPRESSION "OK \\] Isa/KernelsTest.GemmMatchesDoubleReferenceOnEveryTail/wasm")
  add_test(NAME web.browser COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/browser_test.sh $<TARGET_FILE:teach_cli>
                                    $<TARGET_FILE:web_reference> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/web_site.png)
  set_tests_properties(web.browser PROPERTIES PASS_REGULAR_EXPRESSION "web browser: ok" TIMEOUT 240)
endif()
# SIGKILL during a write leaves the previous file intact and only a temp file, removed next time.
add_test(NAME cli.atomic_kill COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/atomic_kill.sh $<TARGET_FILE:teach_cli>
                                      $<TARGET_FILE:atomic_write_helper> ${TEACH_SYSTEM_PYTHON})
set_tests_properties(cli.atomic_kill PROPERTIES PASS_REGULAR_EXPRESSION "atomic writes under SIGKILL: ok")

if(TEACH_TORCH)
  # LibTorch tests: the modules against an independent PyTorch reference, training, and the
  # equality suite of the torch-free inference path against the LibTorch modules.
  file(GLOB_RECURSE TRAIN_TESTS CONFIGURE_DEPENDS model/*.cpp train/*.cpp equality/*.cpp)
  add_executable(teach_train_tests ${TRAIN_TESTS})
  target_link_libraries(teach_train_tests PRIVATE teach_train teach_test_support GTest::gtest_main)
  teach_reuse_pch(teach_train_tests)
  gtest_discover_tests(teach_train_tests DISCOVERY_TIMEOUT 120)
  # Training killed with SIGKILL and resumed reproduces the uninterrupted curve (through teach train).
  add_test(NAME cli.train_kill_resume
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/train_kill_resume.sh $<TARGET_FILE:teach_cli>
                   ${TEACH_SHARED_DIR} ${CMAKE_SOURCE_DIR}/configs/teach_small.json)
  set_tests_properties(cli.train_kill_resume PROPERTIES PASS_REGULAR_EXPRESSION "resumed curve equals")
  # Data-parallel ranks (Gloo over 127.0.0.1): 2 x 8 == 1 x 16 per method, a killed or hung
  # rank, torchrun (tests/cli/train_ranks.sh).
  set(TRAIN_RANKS bash ${CMAKE_SOURCE_DIR}/tests/cli/train_ranks.sh $<TARGET_FILE:teach_train_cli>
                  $<TARGET_FILE:teach_cli> ${TEACH_SHARED_DIR} ${CMAKE_SOURCE_DIR})
  foreach(method teach independent joint)
    add_test(NAME cli.train_ranks_equal_${method} COMMAND ${TRAIN_RANKS} equality ${method})
    set_tests_properties(cli.train_ranks_equal_${method} PROPERTIES PASS_REGULAR_EXPRESSION "<= 1e-5: ok")
  endforeach()
  add_test(NAME cli.train_ranks_fault COMMAND ${TRAIN_RANKS} fault)
  set_tests_properties(cli.train_ranks_fault PROPERTIES PASS_REGULAR_EXPRESSION "resumed 2-rank curve equals")
  add_test(NAME cli.train_ranks_torchrun COMMAND ${TRAIN_RANKS} torchrun)
  set_tests_properties(cli.train_ranks_torchrun PROPERTIES PASS_REGULAR_EXPRESSION "torchrun vs --nproc 2.*<= 1e-5: ok")
  add_test(NAME cli.train_help COMMAND teach_cli train --help)
  set_tests_properties(cli.train_help PROPERTIES PASS_REGULAR_EXPRESSION "teach-train.*--config")
endif()

# The layers (docs/ARCHITECTURE.md): the include graph against cmake/layers.cmake (no wrong-way
# include, no cycle, at most 9 levels), and a wrong-way include failing to compile.
add_test(NAME layers.graph COMMAND ${TEACH_SYSTEM_PYTHON} ${CMAKE_SOURCE_DIR}/scripts/layers.py --max-levels 9)
add_test(NAME layers.doc COMMAND ${TEACH_SYSTEM_PYTHON} ${CMAKE_SOURCE_DIR}/scripts/layers.py --check-doc ${CMAKE_SOURCE_DIR}/docs/ARCHITECTURE.md)
add_test(NAME layers.refuse_wrong_way COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers/wrong_way.sh ${CMAKE_CXX_COMPILER} ${CMAKE_BINARY_DIR})

# cmake --install into a temporary prefix, moved, then used by the installed CLI, a C program
# (pkg-config) and a C++ program (find_package(teach)).
add_test(NAME install.relocate COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
