/* Grid reassembly: one GRID_HEADER plus N GRID_DATA (or GRID_DATA_FD)
 * frames that share a sequence id make one grid.
 *
 * - Frames of one sequence may come in any order (the header last, too).
 * - A frame with a different sequence id starts a new sequence; an
 *   incomplete one in progress is dropped (counted), never handed out.
 * - The last complete grid stays readable (double buffer) while the next
 *   one is assembled; it changes only when a newer grid completes.
 * - Frames of the grid that just completed, duplicates, indices beyond the
 *   header's frame count and data frames in the other layout are rejected.
 *
 * Storage is static: SBD_GRID_MAX_CELLS (define it before including, the
 * same for every file of a build, to change it) bounds rows * cols.
 * The functions below expect frames whose length, CRC and counter were
 * already checked (sbd_decoder does that).
 */
#ifndef SYNET_SBD_GRID_H_
#define SYNET_SBD_GRID_H_

#include <stdint.h>

#include "sbd_result.h"
#include "sbp_protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef SBD_GRID_MAX_CELLS
#define SBD_GRID_MAX_CELLS 4096u /* 64 x 64; 2 KiB per buffer */
#endif
#define SBD_GRID_MAX_BYTES ((SBD_GRID_MAX_CELLS + 1u) / 2u)

typedef struct sbd_grid {
  uint8_t seq;
  uint8_t rows, cols;
  uint8_t kind;   /* SBP_GRID_KIND_* */
  uint8_t layout; /* SBP_GRID_LAYOUT_* */
  uint16_t source_frame;
  uint32_t completed_at; /* caller time of the frame that completed it */
  uint8_t cells[SBD_GRID_MAX_BYTES]; /* packed 4-bit, row-major, cell 2k = low nibble of byte k */
} sbd_grid;

typedef struct sbd_grid_assembler {
  sbd_grid buf[2];
  uint8_t done_idx;  /* buf[done_idx] is the last complete grid (if have_done) */
  uint8_t have_done;
  uint8_t active;      /* a sequence is in progress in buf[!done_idx] */
  uint8_t have_header; /* ... and its header has arrived */
  uint8_t data_layout; /* layout of the data frames received so far */
  uint16_t frames_expected;
  uint16_t frames_received;
  uint16_t index_end; /* highest data index received + 1 */
  uint8_t received[SBP_GRID_MAX_FRAMES / 8u];
  uint32_t completed;
  uint32_t dropped; /* incomplete sequences abandoned */
} sbd_grid_assembler;

void sbd_grid_init(sbd_grid_assembler* a);
/* `data` is a checked 8-byte GRID_HEADER frame. */
sbd_result sbd_grid_on_header(sbd_grid_assembler* a, const uint8_t* data, uint32_t now);
/* `data` is a checked GRID_DATA (layout classic, 8 bytes) or GRID_DATA_FD (64 bytes) frame. */
sbd_result sbd_grid_on_data(sbd_grid_assembler* a, unsigned layout, const uint8_t* data, uint32_t now);
/* The last complete grid, or NULL before the first one. */
const sbd_grid* sbd_grid_last(const sbd_grid_assembler* a);

/* Cell (row, col) of a grid: 0..14 traversability, 15 invalid. Out of range: 15. */
uint8_t sbd_grid_cell(const sbd_grid* g, unsigned row, unsigned col);

#ifdef __cplusplus
}
#endif

#endif /* SYNET_SBD_GRID_H_ */
