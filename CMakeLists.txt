cmake_minimum_required(VERSION 3.25)
project(maskslam VERSION 0.1.0 DESCRIPTION "Monocular visual SLAM that rejects features on moving things" LANGUAGES CXX)

if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

option(MASKSLAM_BUILD_TESTS "Build the Catch2 tests" ${PROJECT_IS_TOP_LEVEL})
option(MASKSLAM_BUILD_BENCH "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(MASKSLAM_BUILD_APPS "Build the command-line tools and examples" ${PROJECT_IS_TOP_LEVEL})
option(MASKSLAM_BUILD_EXAMPLES "Build examples/ too (with MASKSLAM_BUILD_APPS)" ON)
option(MASKSLAM_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(MASKSLAM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MASKSLAM_SANITIZE_THREAD "Build with ThreadSanitizer" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d dnn videoio video)
find_package(Ceres 2.1 REQUIRED)
find_package(Threads REQUIRED)
# report.json: escaping, UTF-8 and non-finite numbers done right instead of by a hand-written writer.
find_package(nlohmann_json 3.11 REQUIRED)

if(MASKSLAM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Under GCC's ASan, Eigen stops trusting malloc's 16-byte alignment (it tests __SANITIZE_ADDRESS__) and
  # switches its inline aligned_malloc to a variant that stores an offset before the block, while the
  # uninstrumented libceres.a keeps plain malloc and free. The linker keeps one copy of each inline function,
  # so a block allocated one way was freed the other (seen in Ceres's sparse Cholesky during global BA).
  # ASan's malloc is 16-byte aligned on x86-64, so telling Eigen so makes both sides agree.
  # The libstdc++ assertions add bounds checks that ASan cannot see: an index past size() but within capacity().
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1 _GLIBCXX_ASSERTIONS)
endif()

if(MASKSLAM_SANITIZE_THREAD)
  if(MASKSLAM_SANITIZE)
    message(FATAL_ERROR "MASKSLAM_SANITIZE and MASKSLAM_SANITIZE_THREAD exclude each other")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
  # src/parallel_for.hpp declares OpenCV's pool hand-offs to TSan, in the uninstrumented renderer too.
  add_compile_definitions(MASKSLAM_TSAN_ANNOTATE)
endif()

# Warnings apply to our own code only; OpenCV, Eigen and Ceres arrive through imported targets, whose
# include directories CMake marks SYSTEM.
add_library(maskslam_warnings INTERFACE)
target_compile_options(maskslam_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)
# GCC 12 reports Eigen's SSE fixed-size vectors (Vector2d returned by value) as maybe-uninitialized at -O3,
# a known false positive inside Eigen's intrinsics; it stays a warning so that real cases remain visible.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(maskslam_warnings INTERFACE -Wno-error=maybe-uninitialized)
endif()

# Three libraries, so that an embedder links the SLAM core alone: maskslam::maskslam (core: geometry,
# features, segmenters, rejectors, backends, the System, datasets, evaluation), maskslam::sim (the rendered
# worlds, for tests and demos) and maskslam::app (the programs' runner and policy registry).
file(GLOB_RECURSE MASKSLAM_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
set(MASKSLAM_SIM_SOURCES ${MASKSLAM_SOURCES})
set(MASKSLAM_APP_SOURCES ${MASKSLAM_SOURCES})
list(FILTER MASKSLAM_SOURCES EXCLUDE REGEX "/src/(sim|app)/")
list(FILTER MASKSLAM_SIM_SOURCES INCLUDE REGEX "/src/sim/")
list(FILTER MASKSLAM_APP_SOURCES INCLUDE REGEX "/src/app/")

add_library(maskslam ${MASKSLAM_SOURCES})
add_library(maskslam::maskslam ALIAS maskslam)
target_compile_features(maskslam PUBLIC cxx_std_20)
target_include_directories(maskslam PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(maskslam
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads
  PRIVATE Ceres::ceres $<BUILD_INTERFACE:maskslam_warnings>)
set_target_properties(maskslam PROPERTIES EXPORT_NAME maskslam POSITION_INDEPENDENT_CODE ON)

add_library(maskslam_sim ${MASKSLAM_SIM_SOURCES})
add_library(maskslam::sim ALIAS maskslam_sim)
target_link_libraries(maskslam_sim PUBLIC maskslam PRIVATE $<BUILD_INTERFACE:maskslam_warnings>)
set_target_properties(maskslam_sim PROPERTIES EXPORT_NAME sim POSITION_INDEPENDENT_CODE ON)
if(MASKSLAM_SANITIZE)
  # The worlds are the other tests' data: rendered instrumented they took most of the sanitizer pass (300 of
  # the loop test's 430 s). So the library the tests and programs link renders uninstrumented, and at -O3
  # (at the build's -O1 a 60-frame world took 8.1 s against 3.6 s), and test_sim checks the renderer in an
  # instrumented copy of its own.
  target_compile_options(maskslam_sim PRIVATE -fno-sanitize=address,undefined -O3)
  add_library(maskslam_sim_checked ${MASKSLAM_SIM_SOURCES})
  target_link_libraries(maskslam_sim_checked PUBLIC maskslam PRIVATE maskslam_warnings)
endif()
if(MASKSLAM_SANITIZE_THREAD)
  # Likewise under ThreadSanitizer: the worlds render on the test's own thread, where TSan has nothing to find.
  target_compile_options(maskslam_sim PRIVATE -fno-sanitize=thread -O3)
endif()

add_library(maskslam_app ${MASKSLAM_APP_SOURCES})
add_library(maskslam::app ALIAS maskslam_app)
target_link_libraries(maskslam_app PUBLIC maskslam
  PRIVATE Ceres::ceres nlohmann_json::nlohmann_json $<BUILD_INTERFACE:maskslam_warnings>)
set_target_properties(maskslam_app PROPERTIES EXPORT_NAME app POSITION_INDEPENDENT_CODE ON)

# Precompiled headers: the standard, Eigen and OpenCV headers that most translation units include are parsed
# once per target instead of once per file. MASKSLAM_PCH=OFF checks that every file includes what it uses.
option(MASKSLAM_PCH "Precompile the common third-party headers" ON)
set(MASKSLAM_COMMON_HEADERS <algorithm> <array> <cmath> <cstddef> <cstdint> <functional> <limits> <map> <memory>
    <mutex> <optional> <span> <sstream> <string> <utility> <vector> <Eigen/Core> <Eigen/Geometry>
    <opencv2/core.hpp> <opencv2/imgproc.hpp>)
# The first target given OWNER compiles the headers; later calls with the same OWNER variable reuse its file,
# which needs the same compile flags (so one owner per kind: libraries, programs, tests).
function(maskslam_precompile target owner_var)
  if(NOT MASKSLAM_PCH)
    return()
  endif()
  get_property(owner GLOBAL PROPERTY MASKSLAM_PCH_${owner_var})
  if(owner)
    target_precompile_headers(${target} REUSE_FROM ${owner})
  else()
    target_precompile_headers(${target} PRIVATE ${MASKSLAM_COMMON_HEADERS} ${ARGN})
    set_property(GLOBAL PROPERTY MASKSLAM_PCH_${owner_var} ${target})
  endif()
endfunction()
# maskslam_sim's flags differ under the sanitizers (it renders uninstrumented), so each library has its own.
foreach(target maskslam maskslam_sim maskslam_sim_checked maskslam_app)
  if(TARGET ${target})
    maskslam_precompile(${target} ${target})
  endif()
endforeach()

install(TARGETS maskslam maskslam_sim maskslam_app EXPORT maskslamTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/maskslam DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# The networks and the vocabulary, found there once the source tree is gone (src/model_files.cpp).
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/maskslam/models)
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/model_files.cpp PROPERTIES COMPILE_DEFINITIONS
  "MASKSLAM_INSTALLED_MODEL_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/maskslam/models\"")
install(EXPORT maskslamTargets NAMESPACE maskslam:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/maskslam)
configure_package_config_file(cmake/maskslamConfig.cmake.in ${PROJECT_BINARY_DIR}/maskslamConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/maskslam)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/maskslamConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/maskslamConfig.cmake ${PROJECT_BINARY_DIR}/maskslamConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/maskslam)

# apps/foo_bar.cpp becomes the program foo-bar, installed; examples/foo_bar.cpp keeps its name, is not
# installed and links the core and the rendered worlds only, as a user's program would.
function(maskslam_add_programs dir tool)
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${dir}/*.cpp)
  foreach(source IN LISTS sources)
    get_filename_component(stem ${source} NAME_WE)
    set(name ${stem})
    if(tool)
      string(REPLACE "_" "-" name ${stem})
    endif()
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE ${ARGN} maskslam_warnings)
    maskslam_precompile(${name} programs)
    if(tool)
      install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    endif()
  endforeach()
endfunction()

if(MASKSLAM_BUILD_APPS)
  maskslam_add_programs(apps TRUE maskslam::app maskslam::sim)
  if(MASKSLAM_BUILD_EXAMPLES)
    maskslam_add_programs(examples FALSE maskslam::maskslam maskslam::sim)
  endif()
endif()

if(MASKSLAM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/bench_*.cpp)
  foreach(source IN LISTS bench_sources)
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE maskslam::maskslam maskslam::sim maskslam_warnings benchmark::benchmark_main)
    maskslam_precompile(${name} programs)
  endforeach()
endif()

if(MASKSLAM_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MASKSLAM_BUILD_FUZZERS needs clang (CXX=clang++)")
  endif()
  # Coverage instrumentation inside the library is what lets the fuzzer see into the parsers.
  target_compile_options(maskslam PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  file(GLOB fuzz_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/fuzz/fuzz_*.cpp)
  foreach(source IN LISTS fuzz_sources)
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE maskslam::maskslam maskslam_warnings)
  endforeach()
endif()

if(MASKSLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
