# Firmware bridge, CAN side: the protocol (synet_bridge.dbc, decoder/sbp_protocol.h),
# the controller-side C99 decoder, the robot-side encoder + transports, the
# controller sim, and their tests. (grid/ is added separately from the top level.)
# On-board parts depend on nothing heavier than the C++ standard library.

# ---- controller-side decoder: portable C99, no heap, no OS calls ----
add_library(synet_can_decoder STATIC
  decoder/sbp_crc8.c decoder/sbd_counter.c decoder/sbd_grid.c decoder/sbd_decoder.c)
target_include_directories(synet_can_decoder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/decoder)
set_target_properties(synet_can_decoder PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
# C flags of its own: the project's warning set has C++-only options.
target_compile_options(synet_can_decoder PRIVATE -Wall -Wextra -pedantic -Wshadow -Wconversion -Wcast-align
  -Wstrict-prototypes)
if(SYNET_WERROR)
  target_compile_options(synet_can_decoder PRIVATE -Werror)
endif()

# ---- robot-side bridge: encoder, transmit queue, transports, heartbeat ----
set(SYNET_CAN_BRIDGE_SOURCES
  src/messages.cpp src/tx_queue.cpp src/bridge_tx.cpp src/heartbeat_sender.cpp
  src/candump_log.cpp src/log_transport.cpp src/clock.cpp src/open_transport.cpp src/message_text.cpp)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  list(APPEND SYNET_CAN_BRIDGE_SOURCES src/socketcan_transport.cpp src/socket_ops.cpp src/socketcan_receiver.cpp)
endif()
add_library(synet_can_bridge STATIC ${SYNET_CAN_BRIDGE_SOURCES})
target_include_directories(synet_can_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# synet_runtime only for Status/Expected.
target_link_libraries(synet_can_bridge PUBLIC synet_can_decoder synet_runtime Threads::Threads)
synet_set_warnings(synet_can_bridge)

# ---- host tools (SocketCAN: Linux only) ----
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_executable(synet_controller_sim tools/controller_sim.cpp tools/sim_options.cpp)
  set_target_properties(synet_controller_sim PROPERTIES OUTPUT_NAME synet-controller-sim)
  target_link_libraries(synet_controller_sim PRIVATE synet_can_bridge)
  synet_set_warnings(synet_controller_sim)

  # A scripted producer for the integration tests (and a wiring example for `synet run`).
  add_executable(synet_bridge_demo tools/bridge_demo.cpp)
  set_target_properties(synet_bridge_demo PROPERTIES OUTPUT_NAME synet-bridge-demo)
  target_link_libraries(synet_bridge_demo PRIVATE synet_can_bridge)
  synet_set_warnings(synet_bridge_demo)
endif()

if(SYNET_BUILD_TESTS)
  add_subdirectory(tests)
endif()

if(SYNET_FUZZ)
  add_subdirectory(fuzz)
endif()
