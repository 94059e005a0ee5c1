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

# --- build identity: version and git commit, regenerated at every build (cmake/build_info.cmake)
set(GPF_BUILD_INFO ${CMAKE_BINARY_DIR}/generated/build_info.cpp)
add_custom_target(gpf_build_info_file
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${GPF_BUILD_INFO}
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${GPF_BUILD_INFO}
  COMMENT "Build identity (git commit)")
add_library(gpf_build_info STATIC ${GPF_BUILD_INFO})
add_dependencies(gpf_build_info gpf_build_info_file)
target_include_directories(gpf_build_info PUBLIC src)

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
# No contraction of a * b + c into FMA anywhere (GCC contracts by default even in ISO mode):
# a build for a newer processor (-march=native) then follows the portable build's trajectories.
target_compile_options(gpf_engine PRIVATE -fno-math-errno -ffp-contract=off)
set_source_files_properties(src/engine/pair_batch.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

# --- stats: accumulators fed by snapshots and collision callbacks ------------------------
add_library(gpf_stats STATIC
  src/stats/run_summary.cpp
  src/stats/channel_statistics.cpp
  src/stats/time_series.cpp
  src/stats/tail_fit.cpp
  src/stats/tail_mle.cpp
  src/stats/wave_analysis.cpp
  src/stats/wave_field.cpp)
# FFTW3 for the wave spectra, Eigen for their least-squares fits.
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(gpf_stats PUBLIC gpf_engine nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::FFTW3 Eigen3::Eigen)
# No errno from sqrt: the field's inner loop then has no call path (and no test) per disk.
set_source_files_properties(src/stats/wave_field.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)

add_executable(wave_field_bench bench/wave_field_bench.cpp)
target_link_libraries(wave_field_bench PRIVATE gpf_stats)

# --- io: files written whole or not at all; the export formats (GSD, extended XYZ) ----------
add_library(gpf_io STATIC
  src/io/atomic_file.cpp
  src/io/checkpoint_file.cpp
  src/io/run_folder.cpp
  src/io/trajectory_spool.cpp
  src/io/gsd_file.cpp
  src/io/xyz_file.cpp)
target_include_directories(gpf_io PUBLIC src)
target_link_libraries(gpf_io PRIVATE nlohmann_json::nlohmann_json)

# --- scene: the scene schema, TOML scenes and sweeps ---------------------------------------
add_library(gpf_scene STATIC
  src/scene/schema.cpp
  src/scene/scene_messages.cpp
  src/scene/scene_reader.cpp
  src/scene/scene_rules.cpp
  src/scene/sweep.cpp
  src/scene/toml_nesting.cpp)
target_link_libraries(gpf_scene PUBLIC gpf_engine nlohmann_json::nlohmann_json PRIVATE PkgConfig::TOMLPP fmt::fmt)

# --- h5md: H5MD 1.1 result files (HDF5 C API; docs/file-format.md) ---------------------------
# FindHDF5 probes the C library with a C test program, so C must be enabled.
enable_language(C)
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(gpf_h5md STATIC
  src/h5md/h5_support.cpp
  src/h5md/h5md_file.cpp
  src/h5md/h5md_reader.cpp)
target_link_libraries(gpf_h5md PUBLIC gpf_engine HDF5::HDF5 PRIVATE gpf_io fmt::fmt)

# --- render: off-screen OpenGL (OSMesa or EGL), disks, colour maps, PNG ---------------------
# libOSMesa is opened at run time (gl_osmesa.cpp), so only its header is needed here; libEGL is
# glvnd's dispatcher and carries no GL symbols. Nothing links libGL: GL entry points come from
# each backend's GetProcAddress (gl_functions.hpp).
pkg_check_modules(OSMESA REQUIRED osmesa)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Freetype REQUIRED)
# Plots and figures (render/plot/): cairo draws them as PNG, SVG and PDF from one layout, and the
# live panels over movie frames (docs/architecture.md says why cairo).
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# Movies (movie_writer.cpp): FFmpeg's libraries, found through their pkg-config files.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
# The shaders are read from the source tree at run time (edit without rebuilding) and embedded
# into the library as a fallback for installed binaries; editing one re-runs this step.
set(GPF_SHADERS disk.vert disk_point.vert disk.frag solid.vert solid.frag)
set(GPF_EMBEDDED_SHADERS "")
foreach(shader IN LISTS GPF_SHADERS)
  file(READ ${CMAKE_SOURCE_DIR}/shaders/${shader} shader_text)
  string(APPEND GPF_EMBEDDED_SHADERS "{\"${shader}\", R\"gpf_glsl(${shader_text})gpf_glsl\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/${shader})
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/generated/render/embedded_shaders.inc
  CONTENT "${GPF_EMBEDDED_SHADERS}" @ONLY)
add_library(gpf_render STATIC
  src/render/gl/gl_context.cpp
  src/render/gl/gl_osmesa.cpp
  src/render/gl/gl_egl.cpp
  src/render/gl/shader.cpp
  src/render/gl/disk_pass.cpp
  src/render/gl/disk_raster.cpp
  src/render/frame/colormap.cpp
  src/render/output/png_writer.cpp
  src/render/frame/text.cpp
  src/render/frame/colorbar.cpp
  src/render/frame/fields.cpp
  src/render/frame/frame_renderer.cpp
  src/render/plot/plot.cpp
  src/render/plot/plot_font.cpp
  src/render/plot/plot_draw.cpp
  src/render/plot/figure_file.cpp
  src/render/frame/camera.cpp
  src/render/frame/spacetime.cpp
  src/render/frame/window_stats.cpp
  src/render/plot/panel_layout.cpp
  src/render/plot/overlay.cpp
  src/render/plot/wave_plots.cpp
  src/render/output/movie_writer.cpp
  src/render/output/movie_concat.cpp
  src/render/output/frame_queue.cpp
  src/render/output/frame_sink.cpp
  src/render/render_benchmark.cpp)
target_include_directories(gpf_render PUBLIC src PRIVATE ${OSMESA_INCLUDE_DIRS}
  ${CMAKE_BINARY_DIR}/generated)
# Installed (see the end of this file): bin/gpf reads share/gpf/shaders, found from its own path.
include(GNUInstallDirs)
set(GPF_INSTALL_SHADERS ${CMAKE_INSTALL_DATADIR}/gpf/shaders)
file(RELATIVE_PATH GPF_INSTALLED_SHADERS_FROM_BIN /${CMAKE_INSTALL_BINDIR} /${GPF_INSTALL_SHADERS})
target_compile_definitions(gpf_render PRIVATE GPF_SHADER_DIR="${CMAKE_SOURCE_DIR}/shaders"
  GPF_INSTALLED_SHADER_DIR="${GPF_INSTALLED_SHADERS_FROM_BIN}")
find_package(Threads REQUIRED)
target_link_libraries(gpf_render PUBLIC Threads::Threads PRIVATE PkgConfig::EGL PkgConfig::LIBAV
  PkgConfig::CAIRO PNG::PNG ZLIB::ZLIB Freetype::Freetype fmt::fmt gpf_io ${CMAKE_DL_LIBS})

add_executable(render_bench bench/render_bench.cpp)
target_link_libraries(render_bench PRIVATE gpf_render)
# PNG writing of real frames, wall and CPU time per frame (bench/png_profile.cpp).
add_executable(png_profile bench/png_profile.cpp)
target_link_libraries(png_profile PRIVATE gpf_render)

# --- run: the run protocol (warm-up, sampling, checkpoints, frames) and its outputs --------
add_library(gpf_run STATIC
  src/run/run_job.cpp
  src/run/run_schedule.cpp
  src/run/sampling_stops.cpp
  src/run/run_estimate.cpp
  src/run/run_file.cpp
  src/run/run_report.cpp
  src/run/stall_watch.cpp
  src/run/wave_output.cpp
  src/run/wave_pictures.cpp
  src/run/frame_session.cpp
  src/run/progress.cpp
  src/run/replica_combine.cpp
  src/run/stop_signal.cpp)
target_link_libraries(gpf_run PUBLIC gpf_engine gpf_stats gpf_io gpf_scene gpf_h5md gpf_render
  gpf_build_info nlohmann_json::nlohmann_json PRIVATE fmt::fmt)

# gpf run's sampling phase at fixed work, for instruction counts (bench/sampling_profile.cpp).
add_executable(sampling_profile bench/sampling_profile.cpp)
target_link_libraries(sampling_profile PRIVATE gpf_run)

# --- theory: kinetic theory of the channel flow, beside the simulation (docs/theory.md) ------
# Nothing of the engine: Chebyshev collocation, Newton and eigenvalues with Eigen.
add_library(gpf_theory STATIC
  src/theory/chebyshev.cpp
  src/theory/channel_flow.cpp
  src/theory/orr_sommerfeld.cpp
  src/theory/stability.cpp)
target_include_directories(gpf_theory PUBLIC src)
target_link_libraries(gpf_theory PUBLIC Eigen3::Eigen PRIVATE fmt::fmt)

# --- sweep: gpf sweep's points, local runner, Slurm arrays, --status and replicas ------------
add_library(gpf_sweep STATIC
  src/sweep/sweep.cpp
  src/sweep/sweep_points.cpp
  src/sweep/sweep_runner.cpp
  src/sweep/child_process.cpp
  src/sweep/sweep_slurm.cpp
  src/sweep/sweep_status.cpp
  src/sweep/sweep_replicas.cpp)
target_link_libraries(gpf_sweep PUBLIC gpf_run nlohmann_json::nlohmann_json PRIVATE fmt::fmt)

# --- figures: the panels of run.h5 files and the paper's figures from a sweep --------------
add_library(gpf_figures STATIC
  src/figures/plot_panels.cpp
  src/figures/paper_figures.cpp
  src/figures/sweep_figures.cpp)
target_link_libraries(gpf_figures PUBLIC gpf_render gpf_h5md nlohmann_json::nlohmann_json
  PRIVATE gpf_io fmt::fmt)

# --- command line -------------------------------------------------------------------------
add_executable(gpf
  src/cli/main.cpp
  src/cli/run_command.cpp
  src/cli/render_command.cpp
  src/cli/sweep_command.cpp
  src/cli/bench_command.cpp
  src/cli/plot_command.cpp
  src/cli/figures_command.cpp
  src/cli/waves_command.cpp
  src/cli/export_command.cpp
  src/cli/theory_command.cpp)
target_link_libraries(gpf PRIVATE gpf_sweep gpf_figures gpf_run gpf_theory fmt::fmt
  nlohmann_json::nlohmann_json)
# An installed gpf runs a bundled scene by its bare name from DIR/share/gpf/scenes.
file(RELATIVE_PATH GPF_INSTALLED_SCENES_FROM_BIN /${CMAKE_INSTALL_BINDIR}
  /${CMAKE_INSTALL_DATADIR}/gpf/scenes)
target_compile_definitions(gpf PRIVATE GPF_INSTALLED_SCENE_DIR="${GPF_INSTALLED_SCENES_FROM_BIN}")

# --- install: cmake --install build --prefix DIR (no root needed with a prefix of one's own) --
# DIR/bin/gpf, its shaders in DIR/share/gpf/shaders (read from there, see shader.hpp), the
# scenes in DIR/share/gpf/scenes, the local Slurm cluster's script in DIR/share/gpf/scripts, and
# README and docs/ in DIR/share/doc/gpf.
install(TARGETS gpf RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY shaders/ DESTINATION ${GPF_INSTALL_SHADERS})
install(DIRECTORY scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/gpf/scenes)
install(PROGRAMS scripts/local-slurm.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/gpf/scripts)
install(DIRECTORY scripts/local-slurm DESTINATION ${CMAKE_INSTALL_DATADIR}/gpf/scripts)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)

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
    tests/engine/test_big_vector.cpp
    tests/engine/test_prediction.cpp
    tests/engine/test_pair_batch.cpp
    tests/engine/test_collision_rules.cpp
    tests/engine/test_event_queue.cpp
    tests/engine/test_initial_state.cpp
    tests/engine/test_event_logic.cpp
    tests/engine/test_checkpoint.cpp
    tests/engine/test_storage_sort.cpp
    tests/engine/test_invariants.cpp
    tests/engine/test_hard_disk_theory.cpp
    tests/engine/test_channel.cpp
    tests/engine/test_states_at.cpp)
  gpf_test(test_common tests/common/test_vocabulary.cpp)
  gpf_test(test_scene tests/scene/test_scene.cpp tests/scene/test_schema.cpp)
  target_link_libraries(test_scene PRIVATE gpf_scene gpf_io)
  gpf_test(test_stats
    tests/stats/test_block_average.cpp
    tests/stats/test_channel_statistics.cpp
    tests/stats/test_tail_mle.cpp
    tests/stats/test_time_series.cpp
    tests/stats/test_stats_engine.cpp
    tests/stats/test_wave_analysis.cpp
    tests/stats/test_wave_field.cpp)
  target_link_libraries(test_stats PRIVATE gpf_stats)
  gpf_test(test_io tests/io/test_run_folder.cpp)
  target_link_libraries(test_io PRIVATE gpf_io nlohmann_json::nlohmann_json)
  gpf_test(test_h5md tests/h5md/test_h5md.cpp)
  target_link_libraries(test_h5md PRIVATE gpf_h5md)
  gpf_test(test_theory tests/theory/test_chebyshev.cpp tests/theory/test_channel_flow.cpp
    tests/theory/test_orr_sommerfeld.cpp tests/theory/test_stability.cpp
    tests/theory/test_theory_command.cpp)
  target_link_libraries(test_theory PRIVATE gpf_theory nlohmann_json::nlohmann_json)
  add_dependencies(test_theory gpf)
  gpf_test(test_cli tests/cli/test_run_command.cpp tests/cli/test_resume.cpp
    tests/cli/test_sweep.cpp tests/cli/test_sweep_points.cpp tests/cli/test_sweep_replicas.cpp
    tests/cli/test_signals.cpp
    tests/cli/test_render_command.cpp tests/cli/test_plot_command.cpp tests/cli/test_robustness.cpp)
  target_link_libraries(test_cli PRIVATE gpf_h5md gpf_io gpf_scene gpf_render nlohmann_json::nlohmann_json
    PkgConfig::LIBAV)
  add_dependencies(test_cli gpf)
  target_sources(test_cli PRIVATE tests/cli/test_waves_command.cpp)
  # Against a real Slurm: scripts/local-slurm.sh starts a one-node cluster for each test
  # (docs/cluster.md); a few minutes, one test at a time. Skipped only where Slurm cannot start.
  add_executable(test_slurm tests/cli/test_slurm.cpp)
  target_link_libraries(test_slurm PRIVATE gpf_engine gpf_h5md GTest::gtest_main
    nlohmann_json::nlohmann_json PkgConfig::LIBAV)
  target_compile_definitions(test_slurm PRIVATE
    GPF_SOURCE_DIR="${CMAKE_SOURCE_DIR}" GPF_BINARY="$<TARGET_FILE:gpf>")
  add_dependencies(test_slurm gpf)
  gtest_discover_tests(test_slurm DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 900 RESOURCE_LOCK local-slurm LABELS slurm)
  # cmake --install into a temporary prefix; the installed gpf draws with its installed shaders.
  add_test(NAME Install.PrefixHoldsGpfShadersScenesAndDocs
    COMMAND ${CMAKE_SOURCE_DIR}/tests/install/test_install.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(Install.PrefixHoldsGpfShadersScenesAndDocs PROPERTIES TIMEOUT 300)
  gpf_test(test_sweep tests/sweep/test_sweep_library.cpp)
  target_link_libraries(test_sweep PRIVATE gpf_sweep)
  gpf_test(test_figures tests/figures/test_figures_library.cpp)
  target_link_libraries(test_figures PRIVATE gpf_figures)
  gpf_test(test_run tests/run/test_error_bars.cpp tests/run/test_run_job.cpp tests/run/test_run_schedule.cpp tests/run/test_waves.cpp
    tests/run/test_wave_pictures.cpp tests/run/test_replica_combine.cpp)
  target_link_libraries(test_run PRIVATE gpf_run)
  # Mutated scenes through the gpf binary: a result or a clean error, never a crash or a hang
  # (GPF_FUZZ_COUNT, GPF_FUZZ_SEED for longer runs; docs/architecture.md#fuzzing).
  gpf_test(test_fuzz tests/fuzz/test_fuzz.cpp)
  add_dependencies(test_fuzz gpf)
  # The reduced reproduction of the paper's qualitative claims (full one: scripts/reproduce.sh).
  gpf_test(test_reproduction tests/reproduction/test_claims.cpp)
  target_include_directories(test_reproduction PRIVATE tests/cli)
  target_link_libraries(test_reproduction PRIVATE gpf_h5md nlohmann_json::nlohmann_json
    PkgConfig::LIBAV)
  add_dependencies(test_reproduction gpf)
  gpf_test(test_render tests/render/test_render.cpp tests/render/test_frame.cpp
    tests/render/test_plot.cpp tests/render/test_camera.cpp tests/render/test_spacetime.cpp
    tests/render/test_reference.cpp tests/render/test_disk_paths.cpp
    tests/render/test_wave_plots.cpp)
  target_link_libraries(test_render PRIVATE gpf_render fmt::fmt)
  # run.h5 checked against H5MD 1.1 and its units module with h5py, requirement by requirement.
  add_test(NAME h5md_conformance
    COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/h5md/check_h5md_conformance.py)
  set_tests_properties(h5md_conformance PROPERTIES ENVIRONMENT "GPF_BINARY=$<TARGET_FILE:gpf>")
  # Every code block of README.md and docs/*.md, run on fast copies of the scenes: one test per
  # page (doc_blocks.README, doc_blocks.plots, ...), each in a scratch folder of its own, so that
  # ctest -j spreads them.
  file(GLOB gpf_doc_pages CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/docs/*.md)
  foreach(page ${CMAKE_SOURCE_DIR}/README.md ${gpf_doc_pages})
    file(RELATIVE_PATH page_path ${CMAKE_SOURCE_DIR} ${page})
    get_filename_component(page_name ${page} NAME_WE)
    add_test(NAME doc_blocks.${page_name}
      COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/docs/run_doc_blocks.py
      --source ${CMAKE_SOURCE_DIR} --gpf $<TARGET_FILE:gpf> --doc ${page_path})
    set_tests_properties(doc_blocks.${page_name} PROPERTIES TIMEOUT 900 LABELS doc_blocks)
  endforeach()
  # docs/cluster.md starts and stops the one-node cluster that test_slurm uses too.
  set_tests_properties(doc_blocks.cluster PROPERTIES RESOURCE_LOCK local-slurm)
  # docs/reproduction.md follows from the committed results and claims; the chain from gpf sweep
  # through the results files to --check, which fails on an edited or mixed results file.
  add_test(NAME reproduction_report
    COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/reproduction/test_report.py)
  set_tests_properties(reproduction_report PROPERTIES ENVIRONMENT "GPF_BINARY=$<TARGET_FILE:gpf>"
    TIMEOUT 300)
  # summary.json has exactly the keys docs/file-format.md documents, each with its unit.
  add_test(NAME summary_schema
    COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/run/check_summary_schema.py
    --doc ${CMAKE_SOURCE_DIR}/docs/file-format.md)
  set_tests_properties(summary_schema PROPERTIES ENVIRONMENT "GPF_BINARY=$<TARGET_FILE:gpf>")
  # scripts/wave-study.py on tiny runs: its criteria, its report and --check; the committed
  # docs/density-wave-study.md against its results file.
  add_test(NAME wave_study COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/scripts/test_wave_study.py)
  set_tests_properties(wave_study PROPERTIES ENVIRONMENT "GPF_BINARY=$<TARGET_FILE:gpf>"
    TIMEOUT 600)
  # gpf export read back by the field's own readers (Debian's python3-gsd and python3-ase) and
  # compared frame by frame with run.h5 read by h5py.
  add_test(NAME export COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/export/test_export.py)
  set_tests_properties(export PROPERTIES ENVIRONMENT "GPF_BINARY=$<TARGET_FILE:gpf>")
  # Reads movies back with libavformat/libavcodec, independently of the writer.
  gpf_test(test_movie tests/render/test_movie.cpp)
  target_link_libraries(test_movie PRIVATE gpf_render PkgConfig::LIBAV)
endif()
