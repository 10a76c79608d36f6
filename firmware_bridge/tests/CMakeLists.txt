# Bridge tests. Unit tests (label unit) run on any host; the CAN tests
# (label can) need python3-can and, for vcan, can-vm (or a kernel with vcan).
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB SYNET_CAN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  list(FILTER SYNET_CAN_TEST_SOURCES EXCLUDE REGEX ".*/socketcan_transport_test\\.cpp$")
endif()
add_executable(synet_can_tests ${SYNET_CAN_TEST_SOURCES})
target_link_libraries(synet_can_tests PRIVATE synet_can_bridge GTest::gtest_main)
synet_set_warnings(synet_can_tests)
gtest_discover_tests(synet_can_tests TEST_PREFIX "can." DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit TIMEOUT 60)

# The decoder as firmware builds it: strict C99, and no libc beyond memcpy/memset.
add_test(NAME can.decoder_portable_c99
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_decoder_portable.sh ${CMAKE_C_COMPILER}
          ${PROJECT_SOURCE_DIR}/firmware_bridge/decoder ${CMAKE_CURRENT_BINARY_DIR}/portable ${CMAKE_NM})
set_tests_properties(can.decoder_portable_c99 PROPERTIES LABELS unit TIMEOUT 120)

if(NOT TARGET synet_bridge_demo)
  return()  # the tools below need SocketCAN (Linux)
endif()

# candump logs from the log: transport, read back by python-can and decoded with the DBC.
add_test(NAME can.log_roundtrip_dbc
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/log_roundtrip.sh $<TARGET_FILE_DIR:synet_bridge_demo>
          ${PROJECT_SOURCE_DIR}/firmware_bridge ${CMAKE_CURRENT_BINARY_DIR}/log_roundtrip)
set_tests_properties(can.log_roundtrip_dbc PROPERTIES LABELS can TIMEOUT 300)

# Real SocketCAN (vcan) in can-vm: sender + candump + controller sim, kill,
# malformed frames, error frames, link down/up, ENOBUFS. One VM boot.
# With the synet program (built when OpenCV is there), also the real pipeline:
# obstacle frame -> STOP within a frame period, synet run killed -> STOP, replay.
set(SYNET_VCAN_PROGRAM "")
if(TARGET synet)
  set(SYNET_VCAN_PROGRAM $<TARGET_FILE:synet>)
endif()
add_test(NAME can.vcan_integration
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan/run_vcan_tests.sh $<TARGET_FILE_DIR:synet_bridge_demo>
          ${CMAKE_CURRENT_BINARY_DIR}/vcan ${SYNET_VCAN_PROGRAM})
set_tests_properties(can.vcan_integration PROPERTIES LABELS can TIMEOUT 600 RUN_SERIAL TRUE)
