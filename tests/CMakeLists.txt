find_package(GTest REQUIRED)
include(GoogleTest)

add_library(hrc_test_util INTERFACE)
target_include_directories(hrc_test_util INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# temporary files go below the build tree, so that two checkouts testing at once never collide
set(HRC_TEST_TMPDIR ${CMAKE_BINARY_DIR}/test_tmp)
file(MAKE_DIRECTORY ${HRC_TEST_TMPDIR})

# one test file per source file
set(HRC_TESTS config process ssm ssm_law ssm_iso15066 ssm_zones ssm_iso15066_speed human rng cell_model motion twin twin_state separation observation env episode policy eval metrics
    vec_env gae ppo ppo_math ppo_grad network sweep regression timeline plot renderer video episode_video scene apps
    thread_pool file_io byte_io legacy_formats registry subprocess hostile hostile_outputs hostile_bounds rollout frontier tracker intent human_trace distributed
    cell_state track_session server remote_policy text stopping commission cell cell_expr sensors)
# the tests that run threads (worker pools, trainers, ranks, servers) carry the label
# `unit-threads` instead of `unit` (`ctest -L unit` selects both: -L is a regular expression):
# ThreadSanitizer runs those (scripts/sanitize.sh); AddressSanitizer runs all of them.
# Whole files, and the cases of two files that mostly check refusals of bad input:
set(HRC_THREADED_TESTS thread_pool vec_env env twin ppo eval rollout frontier distributed
    cell_state track_session server remote_policy)
set(HRC_THREADED_CASES_hostile "HostileTest.NanWeightsAreRefusedAtLoadWithManyThreads:\
HostileTest.KilledAndResumed*:HostileTest.Rendezvous*:HostileTest.RankStartedAlone*:\
HostileTest.SlowClients*:HostileTest.ARequestThatArrivesTooSlowly*:\
HostileTest.ConnectionsBeyondTheLimit*:HostileTest.ReloadOfAFifo*")
set(HRC_THREADED_CASES_apps "AppsTest.EvalWritesJsonAndTable:AppsTest.TrainWritesRunFolder*:\
AppsTest.TrainImitates*:AppsTest.ServeStopsPromptly*")
foreach(name ${HRC_TESTS})
  add_executable(${name}_test ${name}_test.cc)
  target_link_libraries(${name}_test PRIVATE hrc_learner hrc_renderer hrc_test_util
                        GTest::gtest_main)
  target_compile_options(${name}_test PRIVATE ${HRC_WARNINGS})
  target_compile_definitions(${name}_test PRIVATE
    HRC_SOURCE_DIR="${CMAKE_SOURCE_DIR}" HRC_BINARY_DIR="${CMAKE_BINARY_DIR}")
  if(name STREQUAL "regression")
    continue()
  endif()
  set(props TIMEOUT 900 ENVIRONMENT TEST_TMPDIR=${HRC_TEST_TMPDIR})
  if(DEFINED HRC_THREADED_CASES_${name})
    # discovered twice, with complementary filters
    gtest_discover_tests(${name}_test TEST_FILTER "${HRC_THREADED_CASES_${name}}"
                         DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS unit-threads ${props})
    gtest_discover_tests(${name}_test TEST_FILTER "-${HRC_THREADED_CASES_${name}}"
                         DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit ${props})
  elseif(name IN_LIST HRC_THREADED_TESTS)
    gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS unit-threads ${props})
  else()
    gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit ${props})
  endif()
endforeach()
# the committed baseline (tests/regression/baseline.yaml) runs under the label `regression`
gtest_discover_tests(regression_test DISCOVERY_TIMEOUT 60 TEST_FILTER "-RegressionSuite.*"
                     PROPERTIES LABELS unit ENVIRONMENT TEST_TMPDIR=${HRC_TEST_TMPDIR})
gtest_discover_tests(regression_test DISCOVERY_TIMEOUT 60 TEST_FILTER "RegressionSuite.*"
                     TEST_PREFIX "regression:" PROPERTIES LABELS regression TIMEOUT 600
                     ENVIRONMENT TEST_TMPDIR=${HRC_TEST_TMPDIR})
add_dependencies(regression_test hrc_eval)
# the math tests include the learner's internal torch and Eigen headers
foreach(name ppo_math ppo_grad network)
  target_include_directories(${name}_test SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
  target_link_libraries(${name}_test PRIVATE ${TORCH_LIBRARIES} Eigen3::Eigen)
endforeach()
add_dependencies(apps_test hrc_eval hrc_bench hrc_train hrc_render hrc_sweep hrc_frontier hrc_serve)
target_include_directories(hostile_test PRIVATE ${CMAKE_SOURCE_DIR}/apps)  # slow_clients.h
add_dependencies(hostile_test hrc_eval hrc_bench hrc_train hrc_render hrc_sweep hrc_frontier hrc_serve)
add_dependencies(hostile_outputs_test hrc_eval hrc_commission hrc_render hrc_sweep hrc_frontier
                 hrc_train)
add_dependencies(distributed_test hrc_train)
add_dependencies(hostile_bounds_test hrc_eval)
# the OpenAPI document against the examples hrc_serve prints (Debian's python3-jsonschema)
add_test(NAME openapi_examples
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/openapi_test.py
                 $<TARGET_FILE:hrc_serve>)
set_tests_properties(openapi_examples PROPERTIES LABELS unit TIMEOUT 300)
# the service's tests speak HTTP themselves
foreach(name cell_state track_session server remote_policy hostile cell)
  target_link_libraries(${name}_test PRIVATE hrc_service PkgConfig::HTTPLIB)
endforeach()
# the Python module hrc_twin's suite (tests/python/test_*.py; Debian's python3-pytest, numpy and
# python3-torch): the package in ${CMAKE_BINARY_DIR}/python, compared with this build's hrc_eval.
# tests/python/pytest.ini collects only test_*.py (openapi_test.py is the entry above). It needs
# the whole build (hrc_twin_core and hrc_eval), as every ctest run here follows one. No
# __pycache__ is written into the source tree.
if(HRC_BUILD_PYTHON)
  add_test(NAME python_module
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
                   -c ${CMAKE_CURRENT_SOURCE_DIR}/python/pytest.ini
                   ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES LABELS unit TIMEOUT 600
                       ENVIRONMENT "HRC_BINARY_DIR=${CMAKE_BINARY_DIR};TEST_TMPDIR=${HRC_TEST_TMPDIR};PYTHONDONTWRITEBYTECODE=1")
endif()
