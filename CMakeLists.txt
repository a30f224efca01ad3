cmake_minimum_required(VERSION 3.16)
project(swarm_teleop LANGUAGES C CXX)

# ---------------------------------------------------------------------------------------
# swarm_teleop: semiautonomous haptic teleoperation of multiple UAVs (Lee et al., T-Mech 2013).
# Layers (see docs/architecture.md):
#   swarm_teleop_core   ROS-free, LCM-free control library (Eigen + std only)   src/core
#   swarm_teleop_config system configuration (YAML -> core structs)             src/config
#   swarm_teleop_links  hardware links: LCM channels, wire types, conversions    src/links
#   adapters / nodes    ROS 1 wiring (nodes link core, config, links; never sim)  src/, nodes/
#   simulator           Bullet world, haptic device, scenario runner             sim/
# ---------------------------------------------------------------------------------------

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Executables in lib/swarm_teleop find the package's libraries in lib/ without sourcing a
# setup file, so that tools run directly from the install space (docs/scenarios.md).
set(CMAKE_INSTALL_RPATH "$ORIGIN;$ORIGIN/..;$ORIGIN/../../lib")  # $ORIGIN: libs find each other
add_compile_options(-Wall -Wextra -Wpedantic)

set(SWARM_TELEOP_ROS_DEPS roscpp rospy std_msgs geometry_msgs nav_msgs visualization_msgs
    diagnostic_msgs diagnostic_updater dynamic_reconfigure tf2 tf2_ros rosgraph_msgs sensor_msgs)
find_package(catkin REQUIRED COMPONENTS ${SWARM_TELEOP_ROS_DEPS} message_generation)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
# Bullet in DOUBLE precision on purpose (bullet-float64.pc adds -DBT_USE_DOUBLE_PRECISION):
# the core and the physics exchange states without narrowing. Every file that includes a
# Bullet header is in swarm_teleop_sim and gets the definition from this target.
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)

# The Python package swarm_teleop (python/swarm_teleop: the simulator's wrapper and the Gymnasium
# environments; docs/python.md), merged with the generated messages: before generate_messages.
catkin_python_setup()
# The project's virtual environment (.venv, made by make deps: Gymnasium over Debian's Python and
# its packages) first on PATH once install/setup.sh is sourced, when it exists.
set(SWARM_TELEOP_VENV ${PROJECT_SOURCE_DIR}/.venv)
catkin_add_env_hooks(50.swarm_teleop_venv SHELLS sh DIRECTORY ${PROJECT_SOURCE_DIR}/cmake/env-hooks)
# The native module swarm_teleop._sim (sim/python) is built with pybind11 (Debian's pybind11-dev)
# for the interpreter the build runs with (/usr/bin/python3, PYTHON_EXECUTABLE).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
find_package(pybind11 CONFIG REQUIRED)

# ROS messages and services between the project's own layers (ENU on every topic; msg/*.lcm are
# the hardware links, generated separately by cmake/swarm_teleop_lcm.cmake).
add_message_files(DIRECTORY msg FILES
  VpState.msg HapticFeedback.msg MasterCommand.msg MasterState.msg AttitudeSetpoint.msg SafeStatus.msg
  Heartbeat.msg TrackingWindow.msg)
add_service_files(DIRECTORY srv FILES SetAgentSets.srv SetFeedbackMode.srv SafeCommand.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
# Runtime gains (dynamic_reconfigure): cfg/*.cfg -> swarm_teleop/<Name>Config.h, before catkin_package.
generate_dynamic_reconfigure_options(cfg/PositionGains.cfg cfg/AttitudeGains.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES swarm_teleop_core swarm_teleop_stack swarm_teleop_config swarm_teleop_links swarm_teleop_sim swarm_teleop_sim_lcm
            swarm_teleop_viz_geometry swarm_teleop_adapters swarm_teleop_ros
  CATKIN_DEPENDS ${SWARM_TELEOP_ROS_DEPS} message_runtime
  DEPENDS EIGEN3
)

# ---------------------------------------------------------------- core library (ROS-free)
# One small unit per paper concept, one .cpp per header (include/swarm_teleop/core/).
# The list is globbed so adding a unit is adding its two files; test_layering
# checks that none of them includes a ROS or LCM header.
file(GLOB SWARM_TELEOP_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_library(swarm_teleop_core ${SWARM_TELEOP_CORE_SOURCES})
target_include_directories(swarm_teleop_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_core PUBLIC Eigen3::Eigen)

# ---------------------------------------------------------------- the per-UAV stack (ROS-free)
# Each layer of one UAV composed once from core units (include/swarm_teleop/stack): the nodes
# and the scenario runner both fly these.
file(GLOB SWARM_TELEOP_STACK_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/stack/*.cpp)
add_library(swarm_teleop_stack ${SWARM_TELEOP_STACK_SOURCES})
target_include_directories(swarm_teleop_stack PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_stack PUBLIC swarm_teleop_core)

# ---------------------------------------------------------------- wire types (LCM-free)
# What travels on the hardware links and how a link misbehaves, without a transport
# (include/swarm_teleop/wire: sensor samples and their limits, the network link model, the
# setpoint-stream faults). Header-only over the core: the configuration, the simulator and the
# scenario runner use them without LCM; the LCM transport (swarm_teleop_links) builds on them.
add_library(swarm_teleop_wire INTERFACE)
target_include_directories(swarm_teleop_wire INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_wire INTERFACE swarm_teleop_core)

# ---------------------------------------------------------------- configuration (YAML)
# Strict YAML loading of formations, scenarios and gains into core parameter structs.
file(GLOB SWARM_TELEOP_CONFIG_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/config/*.cpp)
add_library(swarm_teleop_config ${SWARM_TELEOP_CONFIG_SOURCES})
target_include_directories(swarm_teleop_config PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_config PUBLIC swarm_teleop_core swarm_teleop_stack swarm_teleop_wire ${YAML_CPP_LIBRARIES})

# ---------------------------------------------------------------- simulator (Bullet)
file(GLOB SWARM_TELEOP_SIM_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/sim/src/*.cpp)
add_library(swarm_teleop_sim ${SWARM_TELEOP_SIM_SOURCES})
target_include_directories(swarm_teleop_sim PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sim/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_sim PUBLIC swarm_teleop_core swarm_teleop_wire swarm_teleop_config PRIVATE PkgConfig::BULLET)

# ---------------------------------------------------------------- adapters (ROS <-> core)
# The one place where ROS messages (ENU/FLU) meet the core's structs (NED/FRD).
# viz_geometry is ROS-free (marker shapes, colours): its own library, shared by viz_node's
# adapters and the OSMesa snapshots.
# frames.hpp is the one place of the ENU/FLU <-> NED/FRD conversion: header-only, ROS-free.
add_library(swarm_teleop_frames INTERFACE)
target_include_directories(swarm_teleop_frames INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_frames INTERFACE swarm_teleop_core)
add_library(swarm_teleop_viz_geometry src/adapters/viz_geometry.cpp)
target_include_directories(swarm_teleop_viz_geometry PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_viz_geometry PUBLIC swarm_teleop_core swarm_teleop_frames)
file(GLOB SWARM_TELEOP_ADAPTER_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/adapters/*.cpp)
list(REMOVE_ITEM SWARM_TELEOP_ADAPTER_SOURCES ${PROJECT_SOURCE_DIR}/src/adapters/viz_geometry.cpp)
add_library(swarm_teleop_adapters ${SWARM_TELEOP_ADAPTER_SOURCES})
target_include_directories(swarm_teleop_adapters PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> ${catkin_INCLUDE_DIRS} ${CATKIN_DEVEL_PREFIX}/include)
target_link_libraries(swarm_teleop_adapters PUBLIC swarm_teleop_core swarm_teleop_frames swarm_teleop_viz_geometry ${catkin_LIBRARIES})
add_dependencies(swarm_teleop_adapters ${PROJECT_NAME}_generate_messages_cpp)

# ---------------------------------------------------------------- ROS real-time infrastructure
# Periodic loops with absolute deadlines on ROS time, loop diagnostics, strict rosparams.
add_library(swarm_teleop_ros src/ros/periodic_loop.cpp src/ros/loop_diagnostics.cpp src/ros/params.cpp)
target_include_directories(swarm_teleop_ros PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> ${catkin_INCLUDE_DIRS})
target_link_libraries(swarm_teleop_ros PUBLIC swarm_teleop_core ${catkin_LIBRARIES})

# The deterministic scenario runner: no ROS master, no LCM.
add_executable(scenario_runner sim/tools/scenario_runner.cpp)
target_link_libraries(scenario_runner swarm_teleop_sim)
# swarm_teleop._sim, into the devel space's package (beside the generated messages) and the
# install space's; it finds libswarm_teleop_sim.so through its RPATH.
pybind11_add_module(swarm_teleop_python_sim MODULE sim/python/sim_module.cpp)
target_link_libraries(swarm_teleop_python_sim PRIVATE swarm_teleop_sim)
set_target_properties(swarm_teleop_python_sim PROPERTIES OUTPUT_NAME _sim
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION}
  INSTALL_RPATH "$ORIGIN/../../..;${CMAKE_INSTALL_PREFIX}/lib" BUILD_RPATH "${CATKIN_DEVEL_PREFIX}/lib")
install(TARGETS swarm_teleop_python_sim LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})
# The machine's reference for the runner's physics (make bench): raw Bullet, N free bodies.
add_executable(bench_bullet sim/tools/bench_bullet.cpp)
target_link_libraries(bench_bullet PRIVATE PkgConfig::BULLET)

# LCM hardware links: message types (lcm-gen at build time), the LCM bridge and sim_node.
option(SWARM_TELEOP_WITH_LCM "Build the LCM types, the LCM bridge and sim_node" ON)
if(SWARM_TELEOP_WITH_LCM)
  include(${PROJECT_SOURCE_DIR}/cmake/swarm_teleop_lcm.cmake)
endif()

# ---------------------------------------------------------------- tools
add_executable(core_demo src/tools/core_demo.cpp)
target_link_libraries(core_demo swarm_teleop_stack)

# ---------------------------------------------------------------- ROS nodes (nodes/)
# One thin roscpp main per layer over the core (Section III-C, Fig. 5); see nodes/README.md.
if(SWARM_TELEOP_WITH_LCM)
  # The node context and process runners, a node's LCM ports, the lockstep clock's ROS adapter.
  add_library(swarm_teleop_node_support src/ros/node_support.cpp src/ros/node_lcm.cpp src/ros/lockstep_clock.cpp)
  # The nodes read the system configuration and speak the hardware links: never the simulator
  # (test_layering checks the sources, test_node_link_deps the built binaries).
  target_link_libraries(swarm_teleop_node_support PUBLIC swarm_teleop_ros swarm_teleop_adapters
    swarm_teleop_config swarm_teleop_links)
  # One UAV's four layers (nodes/uav_layers.hpp), compiled once: each is a node of its own
  # (nodes/node_main.cpp) and, together, uav_stack_node (one process per UAV).
  add_library(swarm_teleop_uav_layers STATIC nodes/vp_node.cpp nodes/position_node.cpp nodes/safe_module_node.cpp
    nodes/attitude_node.cpp)
  target_link_libraries(swarm_teleop_uav_layers PUBLIC swarm_teleop_node_support)
  add_dependencies(swarm_teleop_uav_layers ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
  foreach(layer "vp_node:vpMain" "position_node:positionMain" "safe_module_node:safeMain" "attitude_node:attitudeMain")
    string(REPLACE ":" ";" layer ${layer})
    list(GET layer 0 node)
    list(GET layer 1 body)
    add_executable(${node} nodes/node_main.cpp)
    target_compile_definitions(${node} PRIVATE SWARM_TELEOP_NODE_NAME="${node}" SWARM_TELEOP_NODE_BODY=${body})
    target_link_libraries(${node} swarm_teleop_uav_layers)
    install(TARGETS ${node} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  endforeach()
  add_executable(uav_stack_node nodes/uav_stack_node.cpp)
  target_link_libraries(uav_stack_node swarm_teleop_uav_layers)
  install(TARGETS uav_stack_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  set(SWARM_TELEOP_NODES pspm_master_node viz_node sim_clock_node operator_node link_emulator_node record_gate_node
    setpoint_fault_relay_node)
  foreach(node ${SWARM_TELEOP_NODES})
    if(EXISTS ${PROJECT_SOURCE_DIR}/nodes/${node}.cpp)
      add_executable(${node} nodes/${node}.cpp)
      target_link_libraries(${node} swarm_teleop_node_support)
      add_dependencies(${node} ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
      install(TARGETS ${node} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
    endif()
  endforeach()
  install(TARGETS swarm_teleop_node_support LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  catkin_install_python(PROGRAMS nodes/world_frames.py nodes/flight_monitor.py test/ros/flight_disturber.py
    DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  # flight_monitor.py's modules (observer, injector, recording, judge, table of faults), imported from beside it.
  install(FILES nodes/flight_observer.py nodes/flight_injector.py nodes/flight_recording.py nodes/flight_judge.py nodes/fault_expectations.py
    DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(FILES test/ros/flight_clean.test test/ros/flight_faults.test test/ros/flight_faults_sensors.test test/ros/flight_faults_clock.test test/ros/flight_faults_setpoint.test test/ros/flight_multihost.test test/ros/flight_impaired.test
    test/ros/flight_stalls.test test/ros/flight_ring_into_wall.test test/ros/soak.test DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/test/ros)
endif()

install(TARGETS swarm_teleop_core swarm_teleop_stack swarm_teleop_config swarm_teleop_sim swarm_teleop_viz_geometry swarm_teleop_adapters swarm_teleop_ros
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS core_demo scenario_runner bench_bullet RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/swarm_teleop/ sim/include/swarm_teleop/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---------------------------------------------------------------- tests
if(CATKIN_ENABLE_TESTING)
  # One gtest binary per test/<dir>/test_*.cpp, linked with <library>.
  function(swarm_teleop_add_gtests dir library)
    file(GLOB test_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/${dir}/test_*.cpp)
    foreach(test_src ${test_sources})
      get_filename_component(test_name ${test_src} NAME_WE)
      catkin_add_gtest(${test_name} ${test_src} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
      target_link_libraries(${test_name} ${library} gtest_main)
      target_include_directories(${test_name} PRIVATE ${PROJECT_SOURCE_DIR}/test)
    endforeach()
  endfunction()
  swarm_teleop_add_gtests(core swarm_teleop_core)      # tier 1: core unit and property tests
  swarm_teleop_add_gtests(config swarm_teleop_config)  # YAML loading
  swarm_teleop_add_gtests(stack swarm_teleop_stack)    # the per-UAV layers, both sides of each threshold
  swarm_teleop_add_gtests(sim swarm_teleop_sim)        # tier 2: Bullet vs eqs. (1)-(2)
  swarm_teleop_add_gtests(adapters swarm_teleop_adapters)  # frames and ROS conversions

  # The fuzz corpus replayed through the fuzz harnesses (make fuzz runs them under libFuzzer).
  catkin_add_gtest(test_fuzz_corpus test/fuzz/test_fuzz_corpus.cpp test/fuzz/fuzz_lcm_links.cpp
                   test/fuzz/fuzz_ros_adapters.cpp test/fuzz/fuzz_system_config.cpp WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_fuzz_corpus swarm_teleop_links swarm_teleop_adapters swarm_teleop_config gtest_main)
  target_include_directories(test_fuzz_corpus PRIVATE ${PROJECT_SOURCE_DIR}/test/fuzz)

  # The whole core composed in closed loop: experiment 1 on the core's own models.
  catkin_run_tests_target(script test_core_demo test_core_demo.xml
    COMMAND "${PROJECT_SOURCE_DIR}/test/scripts/run_core_demo.sh $<TARGET_FILE:core_demo> ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_core_demo.xml"
    DEPENDENCIES core_demo)

  # The scenario_runner contract (docs/scenarios.md): columns, determinism, summary, errors.
  catkin_run_tests_target(script test_scenario_runner_cli test_scenario_runner_cli.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/test_scenario_runner_cli.py $<TARGET_FILE:scenario_runner> ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_scenario_runner_cli.xml"
    DEPENDENCIES scenario_runner)
  # The runner flies the nodes' stack with the Safe Module: each fault caught within 100 ms, lands.
  catkin_run_tests_target(script test_runner_faults test_runner_faults.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/test_runner_faults.py $<TARGET_FILE:scenario_runner> ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_runner_faults.xml"
    DEPENDENCIES scenario_runner)
  # Every Safe Module rule from both sides of its threshold, second faults, restart, master lost.
  catkin_run_tests_target(script test_runner_thresholds test_runner_thresholds.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/test_runner_thresholds.py $<TARGET_FILE:scenario_runner> ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_runner_thresholds.xml"
    DEPENDENCIES scenario_runner)
  # The imperfect-communication campaign, quick grid: E(k) >= 0, (17), no collision or separation.
  catkin_run_tests_target(script test_network_campaign test_network_campaign.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/test_network_campaign.py $<TARGET_FILE:scenario_runner> ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_network_campaign.xml"
    DEPENDENCIES scenario_runner)
  # The Monte Carlo safety campaign, reduced (200 of the 1000 seeds of make campaign).
  catkin_run_tests_target(script test_montecarlo_campaign test_montecarlo_campaign.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/test_montecarlo_campaign.py $<TARGET_FILE:scenario_runner> ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_montecarlo_campaign.xml"
    DEPENDENCIES scenario_runner)
  # The paper's figures: paper_figures.py on short runner flights; PNG validity, not
  # blank, and the plotted numbers agree with the runner's own summary.
  catkin_run_tests_target(script test_paper_figures test_paper_figures.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/test_paper_figures.py $<TARGET_FILE:scenario_runner> ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_paper_figures.xml"
    DEPENDENCIES scenario_runner)

  # flight_monitor.py's modules without a ROS master: the observer fed genpy messages, the judge
  # fed reports that must pass and that must fail, the truth awaited.
  catkin_run_tests_target(script test_flight_monitor_parse test_flight_monitor_parse.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/test_flight_monitor_parse.py ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_flight_monitor_parse.xml ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION}"
    DEPENDENCIES ${PROJECT_NAME}_generate_messages_py)
  # flight_recording.py: the recorder stopped, demoted, signalled; the bag it leaves reindexed.
  catkin_run_tests_target(script test_flight_recording test_flight_recording.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/test_flight_recording.py ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_flight_recording.xml")

  # The Monte Carlo campaign on a Dask cluster across the multi-host bed, a worker killed partway.
  catkin_run_tests_target(script test_campaign_cluster test_campaign_cluster.xml
    COMMAND "bash ${PROJECT_SOURCE_DIR}/test/scripts/test_campaign_cluster.sh ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_campaign_cluster.xml")
  # The Python module and the Gymnasium environments (test/python, pytest) on the install space.
  catkin_run_tests_target(script test_python test_python.xml
    COMMAND "bash ${PROJECT_SOURCE_DIR}/test/scripts/test_python.sh ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_python.xml")

  # The ROS real-time infrastructure, with a real ROS master (rostest).
  find_package(rostest REQUIRED)
  add_rostest_gtest(test_periodic_loop test/ros/periodic_loop.test test/ros/test_periodic_loop.cpp)
  target_link_libraries(test_periodic_loop swarm_teleop_ros)
  add_rostest(test/ros/periodic_loop_sim.test DEPENDENCIES test_periodic_loop)
  add_rostest_gtest(test_params test/ros/params.test test/ros/test_params.cpp)
  target_link_libraries(test_params swarm_teleop_ros)
  catkin_add_gtest(test_latency_histogram test/ros/test_latency_histogram.cpp)
  target_link_libraries(test_latency_histogram swarm_teleop_ros gtest_main)

  # The ROS flight (tier 3): rostest in a private network namespace, from the install space.
  if(SWARM_TELEOP_WITH_LCM)
    # Runtime gains (dynamic_reconfigure) on the real nodes; LCM on memq://, no network.
    add_rostest(test/ros/reconfigure.test DEPENDENCIES position_node attitude_node)
    # Lockstep simulated time, the participant's side, on memq:// (no ROS master).
    catkin_add_gtest(test_lockstep_clock test/ros/test_lockstep_clock.cpp)
    target_link_libraries(test_lockstep_clock swarm_teleop_node_support gtest_main)
    foreach(flight flight_clean flight_faults flight_faults_sensors flight_faults_clock flight_faults_setpoint flight_impaired
        flight_stalls flight_ring_into_wall)
      catkin_run_tests_target(script test_ros_${flight} test_ros_${flight}.xml
        COMMAND "${PROJECT_SOURCE_DIR}/test/scripts/test_ros_flight.sh ${PROJECT_SOURCE_DIR} ${flight}.test ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_ros_${flight}.xml")
    endforeach()
    # The same flight over a bed of hosts (network namespaces, a bridge, ROS and LCM across them).
    catkin_run_tests_target(script test_ros_flight_multihost test_ros_flight_multihost.xml
      COMMAND "${PROJECT_SOURCE_DIR}/test/scripts/test_ros_multihost.sh ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_ros_flight_multihost.xml")
  endif()

  # The layering (docs/architecture.md "Layers of code"): every folder of C++ has a layer, each
  # layer includes only what its row allows, and each target links every layer it includes;
  # test_check_layering breaks each rule on a copy of the tree and sees the check fail.
  catkin_run_tests_target(script test_layering test_layering.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/check_layering.py ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_layering.xml")
  # Defaults in one place: the loaders take every default from the structs they fill.
  catkin_run_tests_target(script test_loader_defaults_source test_loader_defaults_source.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/check_loader_defaults.py ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_loader_defaults_source.xml")
  catkin_run_tests_target(script test_check_layering test_check_layering.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/scripts/test_check_layering.py ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_check_layering.xml")
  if(SWARM_TELEOP_WITH_LCM)
    # The built flight nodes link neither the simulator nor Bullet (ldd of each binary).
    catkin_run_tests_target(script test_node_link_deps test_node_link_deps.xml
      COMMAND "${PROJECT_SOURCE_DIR}/test/scripts/check_node_link_deps.sh $<TARGET_FILE_DIR:uav_stack_node> ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_node_link_deps.xml"
      DEPENDENCIES uav_stack_node sim_node)
  endif()
  # Code and docs cite only what is in the repository (no outside design document, no issue numbers).
  catkin_run_tests_target(script test_self_contained_docs test_self_contained_docs.xml
    COMMAND "${PROJECT_SOURCE_DIR}/test/scripts/check_self_contained_docs.sh ${PROJECT_SOURCE_DIR} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_self_contained_docs.xml")
endif()

# ---- OSMesa snapshots
# PNG snapshots of a flight rendered off-screen, no X server (include/swarm_teleop/render/,
# src/render/, docs: the header of render/snapshot_renderer.hpp). swarm_teleop_render is
# ROS-free: OSMesa (Mesa's libOSMesa exports the GL 1.x API itself; glvnd's libGL is NOT linked,
# it would take the gl* symbols away from the OSMesa context), libpng, the core, and the
# ROS-free viz geometry of the adapters (compiled in: the adapters library itself links ROS).
# Only the bag reader (src/render/ros/, swarm_teleop_render_bag) uses rosbag_storage.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)
# rosbag_storage by hand: Debian's rosbag_storageConfig.cmake pulls pluginlib -> ament_cmake,
# which needs a Python module (ament_package) the ROS 1 build does not have.
find_path(ROSBAG_STORAGE_INCLUDE_DIR rosbag/bag.h)
find_library(ROSBAG_STORAGE_LIBRARY rosbag_storage)
if(NOT ROSBAG_STORAGE_INCLUDE_DIR OR NOT ROSBAG_STORAGE_LIBRARY)
  message(FATAL_ERROR "rosbag_storage not found: install Debian's librosbag-storage-dev (scripts/deps.sh)")
endif()
set(rosbag_storage_INCLUDE_DIRS ${ROSBAG_STORAGE_INCLUDE_DIR})
# rosbag/bag.h includes pluginlib, which Debian installs in ROS 2's per-package include layout.
foreach(sub pluginlib class_loader rcpputils rcutils ament_index_cpp)
  if(IS_DIRECTORY ${ROSBAG_STORAGE_INCLUDE_DIR}/${sub}/${sub})
    list(APPEND rosbag_storage_INCLUDE_DIRS ${ROSBAG_STORAGE_INCLUDE_DIR}/${sub})
  endif()
endforeach()
set(rosbag_storage_LIBRARIES ${ROSBAG_STORAGE_LIBRARY})
file(GLOB SWARM_TELEOP_RENDER_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/render/*.cpp)
add_library(swarm_teleop_render ${SWARM_TELEOP_RENDER_SOURCES})
target_include_directories(swarm_teleop_render PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_render PUBLIC swarm_teleop_core swarm_teleop_frames swarm_teleop_viz_geometry PRIVATE PkgConfig::OSMESA PNG::PNG)
add_library(swarm_teleop_render_bag src/render/ros/bag_track.cpp)
target_include_directories(swarm_teleop_render_bag PRIVATE ${rosbag_storage_INCLUDE_DIRS})
target_link_libraries(swarm_teleop_render_bag PUBLIC swarm_teleop_render PRIVATE swarm_teleop_adapters
  ${rosbag_storage_LIBRARIES})
add_dependencies(swarm_teleop_render_bag ${PROJECT_NAME}_generate_messages_cpp)
add_executable(snapshot_renderer src/tools/snapshot_renderer.cpp)
target_link_libraries(snapshot_renderer swarm_teleop_render swarm_teleop_render_bag swarm_teleop_sim)
install(TARGETS swarm_teleop_render swarm_teleop_render_bag
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION} LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS snapshot_renderer RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
if(CATKIN_ENABLE_TESTING)
  # Real OSMesa, no X: pixel content against the camera's projection, PNG round trip, a short
  # scenario_runner flight, the CLI's exit codes; and the bag reader on a bag written in the test.
  catkin_add_gtest(test_snapshot_renderer test/render/test_snapshot_renderer.cpp WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_snapshot_renderer swarm_teleop_render swarm_teleop_sim gtest_main)
  target_compile_definitions(test_snapshot_renderer PRIVATE
    SWARM_TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SWARM_TELEOP_SCENARIO_RUNNER="$<TARGET_FILE:scenario_runner>"
    SWARM_TELEOP_SNAPSHOT_RENDERER="$<TARGET_FILE:snapshot_renderer>")
  add_dependencies(test_snapshot_renderer scenario_runner snapshot_renderer)
  catkin_add_gtest(test_snapshot_bag test/render/test_snapshot_bag.cpp WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  target_include_directories(test_snapshot_bag PRIVATE ${rosbag_storage_INCLUDE_DIRS})
  target_link_libraries(test_snapshot_bag swarm_teleop_render_bag swarm_teleop_adapters ${rosbag_storage_LIBRARIES} gtest_main)
  add_dependencies(test_snapshot_bag ${PROJECT_NAME}_generate_messages_cpp)
endif()
