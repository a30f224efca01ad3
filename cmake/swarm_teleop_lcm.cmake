# ---------------------------------------------------------------------------------------
# LCM hardware links of swarm_teleop (docs/architecture.md; msg/README.md).
#
# Included from the top-level CMakeLists.txt after project(), catkin_package() and the
# targets swarm_teleop_sim and swarm_teleop_config. Defines:
#   swarm_teleop_lcm_gen     custom target: lcm-gen --cpp of msg/*.lcm at BUILD time, one
#                            command per type (editing a .lcm regenerates only its header)
#   swarm_teleop_lcm_types   INTERFACE library: the generated headers
#                            (#include "swarm_teleop_lcm/imu_t.hpp") + PkgConfig::LCM
#   swarm_teleop_links       the LCM transport of the hardware links: library of src/links/*.cpp
#                            (channels and ports, URLs, preflight, the simulator's pool of
#                            instances, validated conversions, inboxes, the lockstep participant;
#                            headers include/swarm_teleop/links), over the core, the wire types
#                            (swarm_teleop_wire) and LCM only. The flight nodes and the
#                            simulator both link it; it links neither.
#   swarm_teleop_sim_lcm     library of sim/lcm/*.cpp: the simulator's side of the links
#                            (SimBridge, RealTimePacer, LockstepCoordinator; sim/include/.../sim/lcm)
#   sim_node                 executable sim/tools/sim_node.cpp (the LCM-speaking simulator)
# and, with CATKIN_ENABLE_TESTING: one gtest per test/lcm/test_*.cpp, the test-only client
# lcm_test_client and the integration test test_sim_node_netns (runs in a private network
# namespace; needs root).
#
# Debian 12's LCM 1.3.1 ships no CMake config: it is found with pkg-config (lcm.pc needs
# glib-2.0.pc, i.e. libglib2.0-dev). Convention of msg/: one type per file, the file named
# after the struct (imu_t.lcm holds struct imu_t), package swarm_teleop_lcm.
# ---------------------------------------------------------------------------------------

# The package root, independent of the including project (so a scratch project can include
# this file too).
get_filename_component(SWARM_TELEOP_LCM_ROOT "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN_EXECUTABLE lcm-gen)
if(NOT LCM_GEN_EXECUTABLE)
  message(FATAL_ERROR "lcm-gen not found: install Debian's liblcm-bin (scripts/deps.sh)")
endif()

# ------------------------------------------------------------ message types (lcm-gen)
set(SWARM_TELEOP_LCM_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/lcm_gen)
file(GLOB SWARM_TELEOP_LCM_FILES CONFIGURE_DEPENDS ${SWARM_TELEOP_LCM_ROOT}/msg/*.lcm)
if(NOT SWARM_TELEOP_LCM_FILES)
  message(FATAL_ERROR "no LCM types in ${SWARM_TELEOP_LCM_ROOT}/msg/*.lcm")
endif()
set(SWARM_TELEOP_LCM_HEADERS)
foreach(lcm_file ${SWARM_TELEOP_LCM_FILES})
  get_filename_component(lcm_type ${lcm_file} NAME_WE)
  # lcm-gen names its output after the struct, not the file: check the convention at
  # configure time rather than get a missing header at build time.
  file(STRINGS ${lcm_file} lcm_struct_lines REGEX "^[ \t]*struct[ \t]+[A-Za-z_0-9]+")
  file(STRINGS ${lcm_file} lcm_package_lines REGEX "^[ \t]*package[ \t]+")
  list(LENGTH lcm_struct_lines n_structs)
  if(NOT n_structs EQUAL 1 OR NOT lcm_struct_lines MATCHES "struct[ \t]+${lcm_type}([ \t{]|$)"
     OR NOT lcm_package_lines MATCHES "package[ \t]+swarm_teleop_lcm[^A-Za-z0-9_]")
    message(FATAL_ERROR "${lcm_file}: expected exactly one 'struct ${lcm_type}' in "
                        "'package swarm_teleop_lcm;' (one type per file, named after the file)")
  endif()
  set(lcm_header ${SWARM_TELEOP_LCM_GEN_DIR}/swarm_teleop_lcm/${lcm_type}.hpp)
  add_custom_command(
    OUTPUT ${lcm_header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${SWARM_TELEOP_LCM_GEN_DIR}
    COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-std c++11 --cpp-hpath ${SWARM_TELEOP_LCM_GEN_DIR} ${lcm_file}
    DEPENDS ${lcm_file}
    COMMENT "lcm-gen --cpp msg/${lcm_type}.lcm"
    VERBATIM)
  list(APPEND SWARM_TELEOP_LCM_HEADERS ${lcm_header})
endforeach()
add_custom_target(swarm_teleop_lcm_gen DEPENDS ${SWARM_TELEOP_LCM_HEADERS})

add_library(swarm_teleop_lcm_types INTERFACE)
target_include_directories(swarm_teleop_lcm_types INTERFACE
  $<BUILD_INTERFACE:${SWARM_TELEOP_LCM_GEN_DIR}> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_lcm_types INTERFACE PkgConfig::LCM)
# LCM 1.3's lcm_coretypes.h encodes and decodes doubles through an int64_t pointer to them
# (__double_encode_array): type punning that strict aliasing lets the optimiser reorder. With
# -O2 a message filled and encoded in one function went out with its doubles zero
# (test_lcm_reader's DoublesSurviveEncodeAndDecodeInOneFunction). Every user of the types
# compiles without that assumption.
target_compile_options(swarm_teleop_lcm_types INTERFACE -fno-strict-aliasing)
# Followed transitively: every target linking the types waits for the headers.
add_dependencies(swarm_teleop_lcm_types swarm_teleop_lcm_gen)

# ------------------------------------------------------------ hardware links library
file(GLOB SWARM_TELEOP_LINKS_SOURCES CONFIGURE_DEPENDS ${SWARM_TELEOP_LCM_ROOT}/src/links/*.cpp)
add_library(swarm_teleop_links ${SWARM_TELEOP_LINKS_SOURCES})
target_include_directories(swarm_teleop_links PUBLIC
  $<BUILD_INTERFACE:${SWARM_TELEOP_LCM_ROOT}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_links PUBLIC swarm_teleop_core swarm_teleop_wire swarm_teleop_lcm_types)

# ------------------------------------------------------------ bridge library and sim_node
file(GLOB SWARM_TELEOP_SIM_LCM_SOURCES CONFIGURE_DEPENDS ${SWARM_TELEOP_LCM_ROOT}/sim/lcm/*.cpp)
add_library(swarm_teleop_sim_lcm ${SWARM_TELEOP_SIM_LCM_SOURCES})
target_include_directories(swarm_teleop_sim_lcm PUBLIC
  $<BUILD_INTERFACE:${SWARM_TELEOP_LCM_ROOT}/sim/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(swarm_teleop_sim_lcm PUBLIC swarm_teleop_sim swarm_teleop_links)

add_executable(sim_node ${SWARM_TELEOP_LCM_ROOT}/sim/tools/sim_node.cpp ${SWARM_TELEOP_LCM_ROOT}/sim/tools/sim_node_options.cpp
                        ${SWARM_TELEOP_LCM_ROOT}/sim/tools/sim_node_lockstep.cpp)
target_link_libraries(sim_node swarm_teleop_sim_lcm swarm_teleop_sim swarm_teleop_config)

install(TARGETS swarm_teleop_links swarm_teleop_sim_lcm
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS sim_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# Generated headers at include/swarm_teleop_lcm/ (as included: "swarm_teleop_lcm/imu_t.hpp"),
# the .lcm sources in share/swarm_teleop/msg (for lcm-spy / other languages), and the namespace
# runner with the other scripts.
install(FILES ${SWARM_TELEOP_LCM_HEADERS} DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION}/swarm_teleop_lcm)
install(FILES ${SWARM_TELEOP_LCM_FILES} DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/msg)
install(PROGRAMS ${SWARM_TELEOP_LCM_ROOT}/scripts/netns_run.sh DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ------------------------------------------------------------ tests
if(CATKIN_ENABLE_TESTING)
  # test/lcm/test_*.cpp: one per unit of the links (test_channels, test_lcm_urls, test_preflight,
  # test_lcm_links_pool, test_lcm_conversions, test_inbox, test_lcm_reader, test_foreign_channels,
  # test_lockstep_participant; the namespaces of the udpm cases need root), and the simulator's
  # side: the pacer, SimBridge on memq:// with the real Plant (test_lcm_bridge, ...).
  file(GLOB _lcm_tests CONFIGURE_DEPENDS ${SWARM_TELEOP_LCM_ROOT}/test/lcm/test_*.cpp)
  foreach(_src ${_lcm_tests})
    get_filename_component(_name ${_src} NAME_WE)
    catkin_add_gtest(${_name} ${_src} WORKING_DIRECTORY ${SWARM_TELEOP_LCM_ROOT})
    if(TARGET ${_name})
      target_link_libraries(${_name} swarm_teleop_sim_lcm gtest_main)
      target_include_directories(${_name} PRIVATE ${SWARM_TELEOP_LCM_ROOT}/test)
    endif()
  endforeach()

  # The LCM client of the integration test: built with the tests only (colcon builds the
  # 'tests' target of catkin packages), never installed.
  add_executable(lcm_test_client EXCLUDE_FROM_ALL ${SWARM_TELEOP_LCM_ROOT}/test/lcm/lcm_test_client.cpp)
  target_link_libraries(lcm_test_client swarm_teleop_sim_lcm)
  if(TARGET tests)
    add_dependencies(tests lcm_test_client)
  endif()

  # sim_node in real time over real LCM multicast inside a private network namespace, probed
  # by lcm_test_client (IMU rate, quantisation, mocap, climb, haptic response). Both
  # executables are in the same directory (catkin's devel lib/<package>).
  # sim_node's lockstep command line fails clearly (no participant: exit 4; bad values: exit 2).
  catkin_run_tests_target(script test_sim_node_lockstep_cli test_sim_node_lockstep_cli.xml
    COMMAND "${SWARM_TELEOP_LCM_ROOT}/test/scripts/test_sim_node_lockstep_cli.sh $<TARGET_FILE:sim_node> ${SWARM_TELEOP_LCM_ROOT} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_sim_node_lockstep_cli.xml"
    DEPENDENCIES sim_node)
  catkin_run_tests_target(script test_sim_node_netns test_sim_node_netns.xml
    COMMAND "${SWARM_TELEOP_LCM_ROOT}/test/scripts/test_sim_node_netns.sh $<TARGET_FILE_DIR:sim_node> ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/test_sim_node_netns.xml"
    DEPENDENCIES sim_node lcm_test_client)
endif()
