cmake_minimum_required(VERSION 3.22)
project(cagewarp LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    add_compile_options(-Xclang -fno-pch-timestamp)  # lets ccache cache the users of a precompiled header
  endif()
endif()

option(CAGEWARP_SANITIZE "Build the product with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CAGEWARP_BENCHMARKS "Build the benchmarks in tests/bench" ON)
option(CAGEWARP_TESTS "Build the GoogleTest suites in tests/" ON)
# Sanitizer trees: AddressSanitizer + UndefinedBehaviorSanitizer instrument the product (core, render, the
# editor's model, the CLI parsers, the cagewarp program), the code they can find bugs in; the test harness,
# the asset generator and the benchmarks are compiled plainly (about 40% less compile time for a test file)
# and only linked with the runtime, so every product call a test makes is still checked.
# libFuzzer targets (tests/fuzz/fuzz_*.cpp, clang only) imply the sanitizers, and the code that reads input
# (FUZZ_GUIDED_SOURCES below) also gets libFuzzer's coverage instrumentation (fuzzer-no-link); the fuzz
# executables link libFuzzer's driver. Ordinary tests built in this configuration are the sanitizer tests.
# Coverage stays off the numerical code: its comparison hooks made the cage-generation tests 3-4x slower.
option(CAGEWARP_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; implies sanitizers)" OFF)
set(CAGEWARP_SANITIZER_FLAGS "")
if(CAGEWARP_FUZZ OR CAGEWARP_SANITIZE)
  set(CAGEWARP_SANITIZER_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CAGEWARP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CAGEWARP_FUZZ needs clang (libFuzzer): use the 'fuzz' preset or -DCMAKE_CXX_COMPILER=clang++")
  endif()
  file(GLOB FUZZ_GUIDED_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/core/io/*.cpp ${CMAKE_SOURCE_DIR}/core/scene/*.cpp)
  list(APPEND FUZZ_GUIDED_SOURCES ${CMAKE_SOURCE_DIR}/core/deformers/deformer_stack.cpp
       ${CMAKE_SOURCE_DIR}/core/animation/timeline.cpp ${CMAKE_SOURCE_DIR}/core/animation/keyframe_track.cpp
       ${CMAKE_SOURCE_DIR}/app/script.cpp ${CMAKE_SOURCE_DIR}/app/cli_arguments.cpp ${CMAKE_SOURCE_DIR}/app/cli_options.cpp)
  # clang refuses a precompiled header built without the coverage flag, so these files parse their headers
  set_source_files_properties(${FUZZ_GUIDED_SOURCES} PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link
                              SKIP_PRECOMPILE_HEADERS ON)
endif()
# The product's targets: warnings on, sanitizer instrumentation in the sanitizer trees.
function(cagewarp_product_target target)
  target_compile_options(${target} PRIVATE -Wall -Wextra ${CAGEWARP_SANITIZER_FLAGS})
endfunction()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(glm REQUIRED)
find_package(glfw3 3.3 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

# Resources (shaders, assets) are found relative to the executable first, then the source tree,
# so the executable works from any working directory.
set(CAGEWARP_SOURCE_DIR_DEFINE CAGEWARP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# ---- core: geometry, coordinates, weight matrices, file formats. No OpenGL. ----
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/core/*.cpp)
add_library(cagewarp_core STATIC ${CORE_SOURCES})
target_include_directories(cagewarp_core PUBLIC ${CMAKE_SOURCE_DIR})
# Only the file that looks resources up gets the absolute source path, so the compiler cache (ccache, with
# CCACHE_BASEDIR) is shared between checkouts in different folders.
set_source_files_properties(${CMAKE_SOURCE_DIR}/core/base/resources.cpp PROPERTIES
                            COMPILE_DEFINITIONS ${CAGEWARP_SOURCE_DIR_DEFINE})
cagewarp_product_target(cagewarp_core)
target_compile_options(cagewarp_core PRIVATE -march=x86-64-v2)
# Third-party headers nearly every source includes (through core's headers), precompiled once per library:
# parsing Eigen and JSON was most of each file's compile time.
set(CAGEWARP_PCH_HEADERS <Eigen/Dense> <nlohmann/json.hpp> <algorithm> <cmath> <functional> <string> <thread> <vector>)
target_precompile_headers(cagewarp_core PRIVATE ${CAGEWARP_PCH_HEADERS})
target_link_libraries(cagewarp_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
                                     PRIVATE TinyGLTF::TinyGLTF)

# ---- render: one renderer, GLFW window and EGL offscreen backends. No ImGui. ----
# The orbit camera is plain math (glm), its own library so GL-free code (the CLI's option parsers) can use it.
add_library(cagewarp_camera STATIC ${CMAKE_SOURCE_DIR}/render/camera.cpp)
cagewarp_product_target(cagewarp_camera)
target_link_libraries(cagewarp_camera PUBLIC cagewarp_core glm::glm)
file(GLOB RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/render/*.cpp)
list(REMOVE_ITEM RENDER_SOURCES ${CMAKE_SOURCE_DIR}/render/camera.cpp)
if(RENDER_SOURCES)
  add_library(cagewarp_render STATIC ${RENDER_SOURCES})
  target_compile_definitions(cagewarp_render PUBLIC GL_GLEXT_PROTOTYPES)
  cagewarp_product_target(cagewarp_render)
  target_link_libraries(cagewarp_render PUBLIC cagewarp_camera cagewarp_core glm::glm OpenGL::OpenGL OpenGL::EGL glfw)
endif()

# ---- app: the cagewarp executable (editor + batch commands) ----
# The editor's document logic (edit commands + undo history, script parser, background binder, cage generator,
# modified state, autosave and recovery files)
# has no GL or ImGui, so it is a library the tests link directly.
set(EDITOR_MODEL_SOURCES ${CMAKE_SOURCE_DIR}/app/edit_commands.cpp ${CMAKE_SOURCE_DIR}/app/script.cpp
                         ${CMAKE_SOURCE_DIR}/app/editor_binder.cpp ${CMAKE_SOURCE_DIR}/app/editor_deformers.cpp
                         ${CMAKE_SOURCE_DIR}/app/editor_skin.cpp
                         ${CMAKE_SOURCE_DIR}/app/cage_generator_job.cpp
                         ${CMAKE_SOURCE_DIR}/app/document_state.cpp ${CMAKE_SOURCE_DIR}/app/autosave.cpp
                         ${CMAKE_SOURCE_DIR}/app/recovery_files.cpp)
# the transform system (modes, constraints, converters) has no GL or ImGui either
file(GLOB TRANSFORM_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/transform/*.cpp)
list(APPEND EDITOR_MODEL_SOURCES ${TRANSFORM_SOURCES})
add_library(cagewarp_editor_model STATIC ${EDITOR_MODEL_SOURCES})
cagewarp_product_target(cagewarp_editor_model)
target_precompile_headers(cagewarp_editor_model PRIVATE ${CAGEWARP_PCH_HEADERS})
target_link_libraries(cagewarp_editor_model PUBLIC cagewarp_core)
# The batch commands' option parsers, a library so the CLI fuzz target calls them without the commands.
set(CLI_ARGUMENTS_SOURCES ${CMAKE_SOURCE_DIR}/app/cli_options.cpp ${CMAKE_SOURCE_DIR}/app/cli_arguments.cpp)
add_library(cagewarp_cli_arguments STATIC ${CLI_ARGUMENTS_SOURCES})
cagewarp_product_target(cagewarp_cli_arguments)
target_link_libraries(cagewarp_cli_arguments PUBLIC cagewarp_editor_model cagewarp_camera cagewarp_core)
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/*.cpp ${CMAKE_SOURCE_DIR}/app/tools/*.cpp)
list(REMOVE_ITEM APP_SOURCES ${EDITOR_MODEL_SOURCES} ${CLI_ARGUMENTS_SOURCES})
add_executable(cagewarp ${APP_SOURCES})
cagewarp_product_target(cagewarp)
target_precompile_headers(cagewarp PRIVATE ${CAGEWARP_PCH_HEADERS})
target_link_libraries(cagewarp PRIVATE cagewarp_cli_arguments cagewarp_editor_model cagewarp_core)
if(TARGET cagewarp_render)
  target_link_libraries(cagewarp PRIVATE cagewarp_render PkgConfig::IMGUI)
endif()

# ---- asset generator (the default scene is made by this project) ----
# Its pieces (shapes, meshing, the test meshes of the cage generator) are a library the tests and
# benchmarks link; make_assets is the program that writes assets/.
file(GLOB ASSETGEN_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/assets/generator/*.cpp)
list(FILTER ASSETGEN_SOURCES EXCLUDE REGEX "make_assets\\.cpp$")
add_library(cagewarp_assetgen STATIC ${ASSETGEN_SOURCES})
target_compile_options(cagewarp_assetgen PRIVATE -Wall -Wextra)
target_precompile_headers(cagewarp_assetgen PRIVATE ${CAGEWARP_PCH_HEADERS})
target_link_libraries(cagewarp_assetgen PUBLIC cagewarp_core)
add_executable(make_assets ${CMAKE_SOURCE_DIR}/assets/generator/make_assets.cpp)
target_link_libraries(make_assets PRIVATE cagewarp_assetgen)

# ---- tests: one GoogleTest executable per area, test_<area> from tests/<area>/test_*.cpp ----
# One executable per area, not per file: each link pulls in every library, so fewer links build faster.
# Every test is compiled with the same settings, so they share one precompiled header (GoogleTest, Eigen,
# JSON, tinygltf): the headers are parsed once per build instead of once per test.
enable_testing()
include(GoogleTest)
function(cagewarp_test_settings target)
  target_link_libraries(${target} PRIVATE cagewarp_cli_arguments cagewarp_editor_model cagewarp_assetgen cagewarp_core GTest::gtest_main)
  if(TARGET cagewarp_render)
    target_link_libraries(${target} PRIVATE cagewarp_render)
  endif()
  target_compile_definitions(${target} PRIVATE ${CAGEWARP_SOURCE_DIR_DEFINE} CAGEWARP_BINARY="$<TARGET_FILE:cagewarp>"
                                                 CAGEWARP_BUILD_DIR="${CMAKE_BINARY_DIR}"
                                                 CAGEWARP_MAKE_ASSETS="$<TARGET_FILE:make_assets>")
endfunction()
set(TEST_AREAS "")
if(CAGEWARP_TESTS)
  file(GLOB TEST_AREAS LIST_DIRECTORIES true RELATIVE ${CMAKE_SOURCE_DIR}/tests CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*)
  list(FILTER TEST_AREAS EXCLUDE REGEX "^(bench|fuzz|golden)$")
  file(GLOB stray_tests ${CMAKE_SOURCE_DIR}/tests/test_*.cpp)
  if(stray_tests)
    message(FATAL_ERROR "tests must live in an area folder, tests/<area>/test_*.cpp; move: ${stray_tests}")
  endif()
  add_library(cagewarp_test_pch OBJECT ${CMAKE_SOURCE_DIR}/tests/precompiled_headers.cpp)
  cagewarp_test_settings(cagewarp_test_pch)
  target_precompile_headers(cagewarp_test_pch PRIVATE ${CMAKE_SOURCE_DIR}/tests/precompiled_headers.h)
endif()
# Release leg only: a convergence study and full-size quality targets (1-5 minutes each under the sanitizers)
# whose code the sanitizer leg already runs on smaller inputs in the same suites.
set(CAGEWARP_RELEASE_ONLY_TESTS Qmvc.DefaultAccuracyAgainstConverged CageSkin.DefaultSceneMeetsTheTargets
                                CageGeneration.BundledAssetsAreCagedTighterThanTheHandMadeCage)
set(test_filter "")
if(CAGEWARP_SANITIZER_FLAGS)
  list(JOIN CAGEWARP_RELEASE_ONLY_TESTS ":" release_only)
  set(test_filter TEST_FILTER "-${release_only}")
endif()
foreach(area ${TEST_AREAS})
  file(GLOB area_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${area}/test_*.cpp)
  if(NOT area_sources)
    continue()  # a plain file or a folder without tests
  endif()
  add_executable(test_${area} ${area_sources})
  cagewarp_test_settings(test_${area})
  target_precompile_headers(test_${area} REUSE_FROM cagewarp_test_pch)
  add_dependencies(test_${area} cagewarp make_assets)  # tests run the real program and the asset generator
  gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60 ${test_filter} PROPERTIES TIMEOUT 600)
endforeach()

# ---- fuzz targets: one libFuzzer executable per tests/fuzz/fuzz_*.cpp (make fuzz / make test-fuzz) ----
if(CAGEWARP_FUZZ)
  file(GLOB FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_*.cpp)
  add_custom_target(fuzz_targets)
  foreach(src ${FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    cagewarp_product_target(${name})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE cagewarp_cli_arguments cagewarp_editor_model cagewarp_core)
    add_dependencies(fuzz_targets ${name})
  endforeach()
  add_executable(make_fuzz_corpus ${CMAKE_SOURCE_DIR}/tests/fuzz/make_corpus.cpp)
  target_link_libraries(make_fuzz_corpus PRIVATE cagewarp_core)
endif()

# ---- benchmarks (not tests): one executable per tests/bench/bench_*.cpp ----
set(BENCH_SOURCES "")
if(CAGEWARP_BENCHMARKS)
  file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/bench/bench_*.cpp)
endif()
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE cagewarp_assetgen cagewarp_core benchmark::benchmark)
  if(TARGET cagewarp_render)
    target_link_libraries(${name} PRIVATE cagewarp_render)
  endif()
endforeach()
