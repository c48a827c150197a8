find_package(GTest REQUIRED)
include(GoogleTest)

# Paths the tests need: the shared corpus (read in place, never copied) and the
# system interpreter that owns Debian's python3-numpy / python3-torch.
set(TEACH_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "shared/ folder beside the repo")
set(TEACH_SYSTEM_PYTHON "/usr/bin/python3" CACHE FILEPATH "Debian's system python3")
set(TEST_DEFS
  TEACH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  TEACH_SHARED_DIR="${TEACH_SHARED_DIR}"
  TEACH_SYSTEM_PYTHON="${TEACH_SYSTEM_PYTHON}")

# Tests of teach_core: no torch, fast to build, sanitizer friendly.
file(GLOB_RECURSE CORE_TESTS CONFIGURE_DEPENDS core/*.cpp data/*.cpp io/*.cpp eval/*.cpp)
add_executable(teach_core_tests ${CORE_TESTS} test_util.cpp)
target_link_libraries(teach_core_tests PRIVATE teach_core GTest::gtest_main)
target_compile_definitions(teach_core_tests PRIVATE ${TEST_DEFS})
target_include_directories(teach_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(teach_core_tests DISCOVERY_TIMEOUT 60)
# Writes a large file slowly through the atomic writer, for the SIGKILL test below.
add_executable(atomic_write_helper cli/atomic_write_helper.cpp)
target_link_libraries(atomic_write_helper PRIVATE teach_core)

if(TEACH_TORCH)
  file(GLOB_RECURSE TORCH_TESTS CONFIGURE_DEPENDS geometry/*.cpp body/*.cpp features/*.cpp text/*.cpp
    model/*.cpp train/*.cpp generate/*.cpp)
  add_executable(teach_tests ${TORCH_TESTS} test_util.cpp)
  target_link_libraries(teach_tests PRIVATE teach GTest::gtest_main)
  target_compile_definitions(teach_tests PRIVATE ${TEST_DEFS})
  target_include_directories(teach_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  teach_reuse_pch(teach_tests)
  gtest_discover_tests(teach_tests DISCOVERY_TIMEOUT 120)

  # End-to-end tests through the CLI binary.
  add_test(NAME cli.version COMMAND teach_cli --version)
  set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "torch [0-9]+\\.[0-9]+.*BLAS.*threads")
  add_test(NAME cli.help COMMAND teach_cli --help)
  add_test(NAME cli.unknown_subcommand COMMAND teach_cli frobnicate)
  set_tests_properties(cli.unknown_subcommand PROPERTIES WILL_FAIL TRUE)
  add_test(NAME cli.babel_pairs_val COMMAND teach_cli babel-pairs "${TEACH_SHARED_DIR}/data/babel/babel-teach_val.json")
  set_tests_properties(cli.babel_pairs_val PROPERTIES PASS_REGULAR_EXPRESSION "\"pairs_eval\":5720[,}]")
  add_test(NAME cli.babel_pairs_missing_file COMMAND teach_cli babel-pairs "${CMAKE_CURRENT_BINARY_DIR}/no-such-babel.json")
  set_tests_properties(cli.babel_pairs_missing_file PROPERTIES WILL_FAIL TRUE)
  add_test(NAME cli.babel_pairs_missing_amass_dir COMMAND teach_cli babel-pairs "${TEACH_SHARED_DIR}/data/babel/babel-teach_val.json" --amass "${CMAKE_CURRENT_BINARY_DIR}/no-such-amass")
  set_tests_properties(cli.babel_pairs_missing_amass_dir PROPERTIES WILL_FAIL TRUE)
  # Training killed with SIGKILL and resumed reproduces the uninterrupted curve.
  add_test(NAME cli.train_kill_resume
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/train_kill_resume.sh $<TARGET_FILE:teach_cli>
                   ${TEACH_SHARED_DIR} ${CMAKE_SOURCE_DIR}/configs/teach_small.json)
  set_tests_properties(cli.train_kill_resume PROPERTIES PASS_REGULAR_EXPRESSION "resumed curve equals")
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
  # SIGKILL during a write leaves the previous file intact and only a temp file, removed next time.
  add_test(NAME cli.atomic_kill COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cli/atomic_kill.sh $<TARGET_FILE:teach_cli>
                                        $<TARGET_FILE:atomic_write_helper> ${TEACH_SYSTEM_PYTHON})
  set_tests_properties(cli.atomic_kill PROPERTIES PASS_REGULAR_EXPRESSION "atomic writes under SIGKILL: ok")
endif()
