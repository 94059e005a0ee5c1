cmake_minimum_required(VERSION 3.20)
project(gpf VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# The binary lives at build/gpf, as the README promises.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_compile_options(-Wall -Wextra)
# No -ffast-math: the engine relies on IEEE semantics for exact, reproducible event times.

find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 CONFIG QUIET)

# --- engine: event-driven core, no dependency on I/O or rendering -------------------------
add_library(gpf_engine STATIC
  src/engine/cell_grid.cpp
  src/engine/event_queue.cpp
  src/engine/initial_state.cpp
  src/engine/pair_batch.cpp
  src/engine/simulation.cpp)
target_include_directories(gpf_engine PUBLIC src)
# sqrt need not set errno, and no FP exception is ever trapped: both leave every IEEE value as
# it is, and they let the pair kernel compute all lanes and select, i.e. vectorise.
target_compile_options(gpf_engine PRIVATE -fno-math-errno)
set_source_files_properties(src/engine/pair_batch.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

# --- stats: accumulators fed by snapshots and collision callbacks ------------------------
add_library(gpf_stats STATIC
  src/stats/run_summary.cpp)
target_link_libraries(gpf_stats PUBLIC gpf_engine)

# --- io: scene files, summaries -----------------------------------------------------------
add_library(gpf_io STATIC
  src/io/scene.cpp
  src/io/atomic_file.cpp)
target_link_libraries(gpf_io PUBLIC gpf_engine PRIVATE PkgConfig::TOMLPP fmt::fmt nlohmann_json::nlohmann_json)

# --- command line -------------------------------------------------------------------------
add_executable(gpf
  src/cli/main.cpp
  src/cli/run_command.cpp
  src/cli/bench_command.cpp
  src/cli/progress.cpp)
target_link_libraries(gpf PRIVATE gpf_engine gpf_stats gpf_io fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(gpf PRIVATE GPF_VERSION="${PROJECT_VERSION}")

# --- tests --------------------------------------------------------------------------------
include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  function(gpf_test name)
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} PRIVATE gpf_engine GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      GPF_SOURCE_DIR="${CMAKE_SOURCE_DIR}" GPF_BINARY="$<TARGET_FILE:gpf>")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endfunction()
  gpf_test(test_engine
    tests/engine/test_prediction.cpp
    tests/engine/test_pair_batch.cpp
    tests/engine/test_collision_rules.cpp
    tests/engine/test_event_queue.cpp
    tests/engine/test_initial_state.cpp
    tests/engine/test_event_logic.cpp
    tests/engine/test_invariants.cpp
    tests/engine/test_hard_disk_theory.cpp
    tests/engine/test_channel.cpp)
  gpf_test(test_io tests/io/test_scene.cpp)
  target_link_libraries(test_io PRIVATE gpf_io)
  gpf_test(test_cli tests/cli/test_run_command.cpp)
  target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
  add_dependencies(test_cli gpf)
endif()
