cmake_minimum_required(VERSION 3.25)
project(hrc_twin VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(HRC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HRC_BUILD_PYTHON "Build the Python module hrc_twin into build/python" ON)
# the libraries also link into the Python module (a shared object)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(mujoco REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

set(HRC_WARNINGS -Wall -Wextra -Werror -Wno-missing-field-initializers)

# embed the default config and cell so that binaries run from anywhere
set(HRC_GEN ${CMAKE_BINARY_DIR}/generated)
function(hrc_embed input header symbol)
  add_custom_command(
    OUTPUT ${HRC_GEN}/${header}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${HRC_GEN}/${header} -DSYMBOL=${symbol}
            -P ${CMAKE_SOURCE_DIR}/scripts/embed.cmake
    DEPENDS ${input} ${CMAKE_SOURCE_DIR}/scripts/embed.cmake
    COMMENT "Embedding ${input}")
endfunction()
hrc_embed(${CMAKE_SOURCE_DIR}/configs/default.yaml default_config_yaml.h kDefaultConfigYaml)
hrc_embed(${CMAKE_SOURCE_DIR}/mjcf/cell.xml default_cell_xml.h kDefaultCellXml)
hrc_embed(${CMAKE_SOURCE_DIR}/configs/cells/palletizing.yaml default_cell_yaml.h kDefaultCellYaml)

# the twin: physics, human, SSM, process (MuJoCo only, no torch, no rendering)
add_library(hrc_twin
  src/base/config.cc src/base/rng.cc src/twin/cell_expr.cc src/twin/cell.cc src/twin/cell_check.cc src/twin/process.cc src/twin/ssm.cc src/twin/ssm_law.cc
  src/twin/ssm_iso15066.cc src/twin/ssm_zones.cc src/twin/ssm_iso15066_speed.cc src/twin/human.cc src/twin/human_trace.cc src/twin/cell_model.cc
  src/twin/stopping.cc src/twin/motion.cc src/twin/twin.cc src/twin/separation.cc src/twin/free_zone.cc
  src/twin/twin_state.cc src/twin/legacy_formats.cc src/base/thread_pool.cc src/base/file_io.cc src/base/text.cc
  ${HRC_GEN}/default_config_yaml.h ${HRC_GEN}/default_cell_xml.h ${HRC_GEN}/default_cell_yaml.h)
target_include_directories(hrc_twin PUBLIC include PRIVATE ${HRC_GEN})
target_link_libraries(hrc_twin PUBLIC mujoco::mujoco PRIVATE yaml-cpp Threads::Threads Eigen3::Eigen)
target_compile_options(hrc_twin PRIVATE ${HRC_WARNINGS})

# the environment and baseline policies on top of the twin
add_library(hrc_env src/perception/tracker.cc src/perception/intent.cc src/perception/sensors.cc src/env/observation.cc src/env/env.cc src/env/policy.cc src/env/episode.cc src/env/legacy_formats.cc
  src/eval/eval.cc src/env/vec_env.cc src/eval/sweep.cc src/eval/commission.cc src/eval/frontier.cc src/eval/regression.cc src/eval/metrics.cc src/plan/rollout.cc)
target_link_libraries(hrc_env PUBLIC hrc_twin Threads::Threads PRIVATE yaml-cpp
                      nlohmann_json::nlohmann_json)
target_compile_options(hrc_env PRIVATE ${HRC_WARNINGS})

# the learner: the only code that includes torch (ppo.cc, checkpoint.cc, distributed.cc; the rest
# is torch-free)
find_package(Torch REQUIRED)
add_library(hrc_learner src/learner/gae.cc src/learner/ppo.cc src/learner/ppo_grad.cc src/learner/network.cc src/learner/registry.cc
  src/learner/checkpoint.cc src/learner/trained_policy.cc
  src/learner/distributed.cc src/learner/train.cc)
target_include_directories(hrc_learner SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
# glog: libtorch logs through it; the rendezvous silences it while a rank joins
find_library(GLOG_LIBRARY glog REQUIRED)
target_link_libraries(hrc_learner PUBLIC hrc_env PRIVATE ${TORCH_LIBRARIES} Eigen3::Eigen
                      ${GLOG_LIBRARY})
target_compile_options(hrc_learner PRIVATE ${HRC_WARNINGS})

# plots (gnuplot) and episode timelines: read the twin's state, never change it
add_library(hrc_plot src/render/subprocess.cc src/render/timeline.cc src/render/plot.cc)
target_link_libraries(hrc_plot PUBLIC hrc_twin)
target_compile_options(hrc_plot PRIVATE ${HRC_WARNINGS})

# the renderer: OSMesa only (no EGL, no GLFW: MuJoCo's GL loader would pick them), ffmpeg video
find_library(OSMESA_LIBRARY OSMesa REQUIRED)
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
add_library(hrc_renderer src/render/renderer.cc src/render/video.cc src/render/episode_video.cc
  src/render/scene.cc)
target_include_directories(hrc_renderer PRIVATE ${OSMESA_INCLUDE_DIR})
target_link_libraries(hrc_renderer PUBLIC hrc_env hrc_plot PRIVATE ${OSMESA_LIBRARY})
target_compile_options(hrc_renderer PRIVATE ${HRC_WARNINGS})

# the policy service (hrc_serve) and its client: the server parses HTTP/1.1 with Boost.Beast
# (Debian's libboost-dev, header-only; docs/DESIGN.md), the clients (hrc_eval --remote, hrc_bench,
# the tests) speak it with cpp-httplib (Debian's libcpp-httplib-dev, found through pkg-config: its
# header needs the library's build flags)
find_package(Boost 1.74 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(hrc_service src/serve/cell_state.cc src/serve/track_session.cc src/serve/http_server.cc
                        src/serve/openapi.cc src/serve/server.cc src/serve/remote_policy.cc)
target_link_libraries(hrc_service PUBLIC hrc_learner nlohmann_json::nlohmann_json
                      PRIVATE PkgConfig::HTTPLIB Boost::headers)
target_compile_options(hrc_service PRIVATE ${HRC_WARNINGS})

# thin apps
foreach(app hrc_eval hrc_bench hrc_train hrc_render hrc_sweep hrc_frontier hrc_serve hrc_commission)
  add_executable(${app} apps/${app}.cc)
  target_link_libraries(${app} PRIVATE hrc_learner CLI11::CLI11)
  target_compile_options(${app} PRIVATE ${HRC_WARNINGS})
endforeach()
target_link_libraries(hrc_serve PRIVATE hrc_service)
target_link_libraries(hrc_train PRIVATE hrc_plot)
target_link_libraries(hrc_eval PRIVATE hrc_plot hrc_service)
target_link_libraries(hrc_sweep PRIVATE hrc_plot)
target_link_libraries(hrc_commission PRIVATE hrc_plot)
target_link_libraries(hrc_frontier PRIVATE hrc_plot)
target_link_libraries(hrc_render PRIVATE hrc_renderer)
target_link_libraries(hrc_bench PRIVATE hrc_renderer hrc_service PkgConfig::HTTPLIB
                      nlohmann_json::nlohmann_json)

# the Python module hrc_twin (docs/python.md): the extension hrc_twin._core (pybind11, Debian's
# pybind11-dev and python3-dev) for Debian's /usr/bin/python3 (the interpreter of python3-torch
# and python3-pytest), and the package's Python files, both in build/python/hrc_twin
if(HRC_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the interpreter of the Python module")
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(hrc_twin_core MODULE NO_EXTRAS src/python/module.cc)
  set_target_properties(hrc_twin_core PROPERTIES OUTPUT_NAME _core CXX_VISIBILITY_PRESET hidden
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/hrc_twin)
  target_link_libraries(hrc_twin_core PRIVATE hrc_learner hrc_renderer)
  target_compile_options(hrc_twin_core PRIVATE ${HRC_WARNINGS})
  file(GLOB HRC_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/python/hrc_twin/*.py)
  foreach(f ${HRC_PYTHON_FILES})
    get_filename_component(name ${f} NAME)
    configure_file(${f} ${CMAKE_BINARY_DIR}/python/hrc_twin/${name} COPYONLY)
  endforeach()
endif()

if(HRC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
