/* SyNeT bridge CAN protocol: identifiers, frame layouts and field values.
 *
 * This header is the C description of firmware_bridge/synet_bridge.dbc and
 * docs/can-protocol.md; the three must agree (tests check the DBC against
 * frames on a real socket, independently of these constants). It is shared
 * by the C99 decoder (the controller side) and the C++ encoder (the robot
 * computer side), so it uses only <stdint.h>/<stddef.h> and macros.
 *
 * Every message starts with the same two bytes:
 *   byte 0  CRC-8 SAE J1850 over the data ID and bytes 1..len-1 (sbp_crc8.h)
 *   byte 1  rolling counter, +1 (mod 256) per transmitted frame of that ID
 * Multi-byte fields are little-endian (DBC "@1", Intel). Lengths are exact:
 * a frame of a known ID with any other length is rejected.
 */
#ifndef SYNET_SBP_PROTOCOL_H_
#define SYNET_SBP_PROTOCOL_H_

#include <stdint.h>

/* ---- identifiers: 11-bit standard IDs; lower ID = higher bus priority ---- */
#define SBP_ID_COMMAND 0x080u      /* STOP / GO command, 8 bytes */
#define SBP_ID_HEARTBEAT 0x100u    /* runtime health at a fixed rate, 8 bytes */
#define SBP_ID_GRID_HEADER 0x200u  /* grid dimensions + sequence id, 8 bytes */
#define SBP_ID_GRID_DATA 0x201u    /* grid cells, classic CAN, 8 bytes */
#define SBP_ID_GRID_DATA_FD 0x202u /* grid cells, CAN FD, 64 bytes */

#define SBP_LEN_COMMAND 8u
#define SBP_LEN_HEARTBEAT 8u
#define SBP_LEN_GRID_HEADER 8u
#define SBP_LEN_GRID_DATA 8u
#define SBP_LEN_GRID_DATA_FD 64u
#define SBP_MAX_LEN 64u

/* ---- common E2E header ---- */
#define SBP_OFF_CRC 0u
#define SBP_OFF_COUNTER 1u

/* ---- COMMAND (0x080) ---- */
#define SBP_CMD_OFF_COMMAND 2u      /* SBP_COMMAND_* */
#define SBP_CMD_OFF_REASONS 3u      /* SBP_STOP_* bits (why STOP; 0 with GO) */
#define SBP_CMD_OFF_SOURCE_FRAME 4u /* u16: camera frame the decision is based on */
#define SBP_CMD_OFF_OBSTACLE_DM 6u  /* nearest blocked cell, 0.1 m; 255 = none/unknown */
#define SBP_CMD_OFF_RESERVED 7u     /* sent as 0, not checked */

#define SBP_COMMAND_GO 0u
#define SBP_COMMAND_STOP 1u

#define SBP_STOP_OBSTACLE 0x01u /* a non-traversable cell inside the corridor */
#define SBP_STOP_NO_VIEW 0x02u  /* too much of the corridor unseen */
#define SBP_STOP_HOLDING 0x04u  /* hysteresis: clear, but not for long enough yet */
#define SBP_STOP_SAFETY 0x08u   /* safety monitor fault (details: heartbeat faults) */
#define SBP_STOP_STARTUP 0x10u  /* not healthy for enough frames since start */
#define SBP_STOP_SHUTDOWN 0x20u /* the runtime is exiting */
#define SBP_STOP_OPERATOR 0x40u /* requested from outside the pipeline */

#define SBP_OBSTACLE_NONE 255u

/* ---- HEARTBEAT (0x100) ---- */
#define SBP_HB_OFF_STATE 2u   /* bits 0-3: SBP_STATE_*; bits 4-7: SBP_CANFAULT_* */
#define SBP_HB_OFF_FAULTS 3u  /* SBP_FAULT_* bits */
#define SBP_HB_OFF_FRAME 4u   /* frames processed, mod 256 */
#define SBP_HB_OFF_LATENCY 5u /* last frame's capture-to-decision latency, ms; 255 = >=255/unknown */
#define SBP_HB_OFF_MISSES 6u  /* deadline misses since start, mod 256 */
#define SBP_HB_OFF_MODEL 7u   /* model id from the config */

#define SBP_STATE_BOOT 0u     /* starting, no frame processed yet */
#define SBP_STATE_OK 1u       /* running and fresh: the only state that allows GO */
#define SBP_STATE_STALLED 2u  /* the producer did not refresh the heartbeat state in time */
#define SBP_STATE_FAULT 3u    /* the runtime itself demands STOP (see faults) */
#define SBP_STATE_SHUTDOWN 4u /* orderly exit */
#define SBP_STATE_MAX 4u
#define SBP_STATE_MASK 0x0Fu

/* CAN faults, the state byte's high nibble (set by the transport). */
#define SBP_CANFAULT_BUS_OFF 0x10u       /* controller is bus-off (until restarted) */
#define SBP_CANFAULT_ERROR_PASSIVE 0x20u /* controller is error-passive (until active again) */
#define SBP_CANFAULT_CONTROLLER 0x40u    /* overflow/warning/protocol error frames since last beat */
#define SBP_CANFAULT_TX_LOSS 0x80u       /* STOP/heartbeat not sent, or interface down (shed grids do not count) */
#define SBP_CANFAULT_MASK 0xF0u

/* Pipeline faults. Bits 0-6 equal firmware_bridge/grid's SafetyMonitor bits. */
#define SBP_FAULT_DEADLINE 0x01u
#define SBP_FAULT_CAMERA 0x02u
#define SBP_FAULT_BAD_OUTPUT 0x04u
#define SBP_FAULT_INTERNAL 0x08u
#define SBP_FAULT_NO_VIEW 0x10u
#define SBP_FAULT_CAN 0x20u
#define SBP_FAULT_RECOVERING 0x40u
#define SBP_FAULT_STALLED 0x80u /* set by the heartbeat thread, with SBP_STATE_STALLED */

/* ---- GRID_HEADER (0x200) ---- */
#define SBP_GH_OFF_SEQ 2u          /* grid sequence id, +1 per grid (mod 256) */
#define SBP_GH_OFF_ROWS 3u         /* 1..255 */
#define SBP_GH_OFF_COLS 4u         /* 1..255 */
#define SBP_GH_OFF_FORMAT 5u       /* bits 0-3 cell bits (4); 4-5 layout; 6-7 kind */
#define SBP_GH_OFF_SOURCE_FRAME 6u /* u16 */

#define SBP_GRID_CELL_BITS 4u
#define SBP_GRID_LAYOUT_CLASSIC 0u /* data frames on SBP_ID_GRID_DATA */
#define SBP_GRID_LAYOUT_FD 1u      /* data frames on SBP_ID_GRID_DATA_FD */
#define SBP_GRID_KIND_IMAGE 0u     /* image-space rows x cols */
#define SBP_GRID_KIND_GROUND 1u    /* bird's-eye cells on the ground plane */
#define SBP_GRID_FORMAT(layout, kind) \
  ((uint8_t)(SBP_GRID_CELL_BITS | ((unsigned)(layout) << 4) | ((unsigned)(kind) << 6)))

/* ---- GRID_DATA (0x201) / GRID_DATA_FD (0x202) ---- */
#define SBP_GD_OFF_SEQ 2u   /* the header's sequence id */
#define SBP_GD_OFF_INDEX 3u /* data frame index, 0-based */
#define SBP_GD_OFF_CELLS 4u /* packed cells: cell 2k in the low nibble of byte k */
#define SBP_GD_CELLS_CLASSIC 8u
#define SBP_GD_CELLS_FD 120u
#define SBP_GRID_MAX_FRAMES 256u

/* Cell values: 0 = blocked ... 14 = free; 15 = invalid (not seen). */
#define SBP_CELL_MAX_TRAVERSABLE 14u
#define SBP_CELL_INVALID 15u

/* ---- little-endian field helpers ---- */
static inline uint16_t sbp_get_u16(const uint8_t* p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static inline void sbp_put_u16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)(v & 0xFFu);
  p[1] = (uint8_t)(v >> 8);
}

/* Data frames a grid of `cells` cells needs in a layout (0 for an empty grid). */
static inline uint32_t sbp_grid_data_frames(uint32_t cells, unsigned layout) {
  const uint32_t per = layout == SBP_GRID_LAYOUT_FD ? SBP_GD_CELLS_FD : SBP_GD_CELLS_CLASSIC;
  return (cells + per - 1u) / per;
}

#endif /* SYNET_SBP_PROTOCOL_H_ */
