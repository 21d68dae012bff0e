find_package(Catch2 2.13 REQUIRED)
include(Catch)

# Catch2 2.13's main takes ~30 s to compile, so it lives in one object library that every test program shares.
add_library(maskslam_catch_main OBJECT catch_main.cpp)
target_link_libraries(maskslam_catch_main PUBLIC Catch2::Catch2)
# It runs no library code, so the sanitizer builds compile it uninstrumented (under ASan in 12 s, not 35 s).
if(MASKSLAM_SANITIZE)
  target_compile_options(maskslam_catch_main PRIVATE -fno-sanitize=address,undefined)
elseif(MASKSLAM_SANITIZE_THREAD)
  target_compile_options(maskslam_catch_main PRIVATE -fno-sanitize=thread)
endif()

# The timeout guards against a hang. ASan and UBSan run the full-system tests about 7 times slower (the
# masked underwater world: 56 s Release, 427 s instrumented on a loaded 2-core machine), which puts the loop
# test past 600 s there. The SLAM programs' test (127 s instrumented) shares the same guard.
set(test_timeout 600)
if(MASKSLAM_SANITIZE OR MASKSLAM_SANITIZE_THREAD)
  set(test_timeout 1800)
endif()

# Each test program compiles as one translation unit, so that System's, Catch2's and Eigen's templates are
# instantiated once per program instead of once per file (test_slam: 77 CPU s in 12 files, 21 s as one).
# Helpers local to a test file therefore need names of their own within its folder.
option(MASKSLAM_UNITY_TESTS "Compile each test program as one translation unit" ON)

# The flags every test program is compiled with: the libraries' headers, Catch2, the source paths.
function(maskslam_test_flags target)
  target_link_libraries(${target} PRIVATE maskslam::maskslam maskslam_warnings Catch2::Catch2)
  target_compile_definitions(${target} PRIVATE
    MASKSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MASKSLAM_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    MASKSLAM_BINARY_DIR="${PROJECT_BINARY_DIR}")
endfunction()

# The test programs' precompiled header belongs to an empty target of its own: a program that reuses another
# target's header waits until that whole target is built, and the test programs are large translation units.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/pch_owner.cpp "")
add_library(maskslam_test_pch OBJECT ${CMAKE_CURRENT_BINARY_DIR}/pch_owner.cpp)
maskslam_test_flags(maskslam_test_pch)
maskslam_precompile(maskslam_test_pch tests <catch2/catch.hpp>)

function(maskslam_add_test_program name sim)
  add_executable(${name} ${ARGN})
  set_target_properties(${name} PROPERTIES UNITY_BUILD ${MASKSLAM_UNITY_TESTS} UNITY_BUILD_BATCH_SIZE 0)
  maskslam_test_flags(${name})
  target_link_libraries(${name} PRIVATE ${sim} maskslam_catch_main)
  maskslam_precompile(${name} tests)  # reuses maskslam_test_pch's
endfunction()

# Test files per folder, and which of them hold a case tagged TAG.
file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(FILTER test_dirs EXCLUDE REGEX "/(cmake_consumer|data|compile_fail|support)$")
# Ninja starts ready compiles in the order they are defined: slam, sim and segment, the largest programs, go
# first, so that the build does not end with one of them compiling alone.
list(REVERSE test_dirs)
function(maskslam_sources_tagged out tag)
  set(tagged "")
  foreach(source IN LISTS ARGN)
    file(STRINGS ${source} hits REGEX "\\[${tag}\\]")
    if(hits)
      list(APPEND tagged ${source})
    endif()
  endforeach()
  set(${out} ${tagged} PARENT_SCOPE)
endfunction()

if(MASKSLAM_SANITIZE_THREAD)
  # ThreadSanitizer looks at the cases tagged [threaded], those that start threads of their own (System's
  # mapper, loop closer and segmentation, PrefetchedSequence's reader), in one program built from the files
  # that hold them; every other case runs in the Release and ASan passes.
  file(GLOB_RECURSE all_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  maskslam_sources_tagged(threaded_sources threaded ${all_sources})
  maskslam_add_test_program(test_threaded maskslam::sim ${threaded_sources})
  catch_discover_tests(test_threaded TEST_PREFIX "threaded: " TEST_SPEC "[threaded]"
    PROPERTIES TIMEOUT ${test_timeout})
  return()
endif()

# One test program per folder (tests/geometry -> test_geometry), so adding a test file needs no CMake edit.
foreach(dir IN LISTS test_dirs)
  get_filename_component(area ${dir} NAME)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(NOT IS_DIRECTORY ${dir} OR NOT sources)
    continue()
  endif()
  set(sim maskslam::sim)
  if(area STREQUAL "sim" AND TARGET maskslam_sim_checked)
    set(sim maskslam_sim_checked)  # the renderer under the sanitizers (CMakeLists.txt, maskslam_sim)
  endif()
  maskslam_add_test_program(test_${area} ${sim} ${sources})
  target_link_libraries(test_${area} PRIVATE maskslam::app)
  # ctest -j starts the costliest tests first. CI's checkout has no timings from an earlier run, so the full
  # system runs (slam) and the long renders (sim) say so here; otherwise they would start last, in file order,
  # and run one at a time after everything else.
  set(cost 0)
  if(area STREQUAL "slam")
    set(cost 2)
  elseif(area STREQUAL "sim")
    set(cost 1)
  endif()
  # Accuracy checks over whole rendered worlds and the worlds' own statistics over many frames and seeds,
  # tagged [accuracy], carry the label accuracy: the sanitizer pass (scripts/test --sanitize) leaves them out,
  # as the same code runs there in the shorter system, program, real-footage, loop and rendering tests.
  catch_discover_tests(test_${area} TEST_PREFIX "${area}: " TEST_SPEC "~[accuracy]"
    PROPERTIES TIMEOUT ${test_timeout} COST ${cost})
  maskslam_sources_tagged(tagged accuracy ${sources})
  if(tagged)
    catch_discover_tests(test_${area} TEST_PREFIX "${area}: " TEST_SPEC "[accuracy]"
      PROPERTIES TIMEOUT ${test_timeout} COST ${cost} LABELS accuracy)
  endif()
endforeach()

# The reprojection-error test checks the functor under Ceres' own autodiff.
if(TARGET test_backend)
  target_link_libraries(test_backend PRIVATE Ceres::ceres)
endif()

# A user's view of the library: install it, then build a program with find_package(maskslam).
if(NOT MASKSLAM_SANITIZE)
  add_test(NAME cmake_consumer
    COMMAND ${CMAKE_COMMAND}
      -DBINARY_DIR=${PROJECT_BINARY_DIR}
      -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/cmake_consumer
      -DWORK_DIR=${PROJECT_BINARY_DIR}/cmake_consumer_check
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake_consumer/run_check.cmake)
  set_tests_properties(cmake_consumer PROPERTIES TIMEOUT 600)
endif()

# The SLAM programs as a user runs them: every promised output, and exit code 2 on a bad argument.
add_test(NAME slam_program
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/apps/slam_program.sh ${PROJECT_BINARY_DIR}/bin
    ${PROJECT_BINARY_DIR}/slam_program_check)
set_tests_properties(slam_program PROPERTIES TIMEOUT ${test_timeout})
add_test(NAME bad_inputs
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/apps/bad_inputs.sh ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR}/bad_inputs_check)
set_tests_properties(bad_inputs PROPERTIES TIMEOUT ${test_timeout})

# The training tools: a few steps of every architecture must lower the loss and export an ONNX file that
# cv2.dnn loads and that matches torch. Python is not instrumented, so the sanitizer build skips it.
if(NOT MASKSLAM_SANITIZE)
  add_test(NAME training_smoke COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/smoke_test.py)
  set_tests_properties(training_smoke PROPERTIES TIMEOUT 300 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()

# A type that does not model a policy concept must fail to compile with the concept's own message.
foreach(case IN ITEMS "broken_segmenter|Segmenter: segment\\(\\) must return cv::Mat"
                      "broken_rejector|FeatureRejector: needs a member")
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 name)
  list(GET parts 1 expected)
  add_test(NAME compile_fail_${name}
    COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${PROJECT_SOURCE_DIR}/include
      -isystem ${EIGEN3_INCLUDE_DIRS} -isystem ${OpenCV_INCLUDE_DIRS}
      ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/${name}.cpp)
  set_tests_properties(compile_fail_${name} PROPERTIES PASS_REGULAR_EXPRESSION "${expected}" TIMEOUT 300)
endforeach()

# examples/custom_policies.cpp: policies a user writes, through System<...> on a rendered world.
if(TARGET custom_policies)
  add_test(NAME example_custom_policies COMMAND custom_policies 120)
  set_tests_properties(example_custom_policies PROPERTIES TIMEOUT ${test_timeout} LABELS example)
endif()
# examples/DOMAIN_slam.cpp: each preset's System on a folder maskslam-synth renders first (a fixture); 90 % of
# the frames from initialisation on must track (all of them did on seeds 7, 11, 13 and 21). The label example
# keeps the examples out of the sanitizer pass, where the same System, loaders and rejectors already run.
foreach(domain IN ITEMS endoscope driving underwater)
  if(TARGET ${domain}_slam AND TARGET maskslam-synth)
    set(world ${PROJECT_BINARY_DIR}/example_worlds/${domain})
    add_test(NAME example_world_${domain}
      COMMAND maskslam-synth --world ${domain} --frames 60 --width 320 --height 240 --seed 3 --out ${world})
    add_test(NAME example_${domain}_slam COMMAND ${domain}_slam ${world} 0.9)
    set_tests_properties(example_world_${domain} PROPERTIES TIMEOUT ${test_timeout} LABELS example
      FIXTURES_SETUP example_world_${domain})
    set_tests_properties(example_${domain}_slam PROPERTIES TIMEOUT ${test_timeout} LABELS example
      FIXTURES_REQUIRED example_world_${domain})
  endif()
endforeach()
