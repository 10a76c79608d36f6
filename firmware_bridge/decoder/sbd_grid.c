#include "sbd_grid.h"

#include <string.h>

static sbd_grid* work_grid(sbd_grid_assembler* a) { return &a->buf[a->done_idx ^ 1u]; }

static void reset_sequence(sbd_grid_assembler* a) {
  a->active = 0;
  a->have_header = 0;
  a->frames_expected = 0;
  a->frames_received = 0;
  a->index_end = 0;
  memset(a->received, 0, sizeof a->received);
}

void sbd_grid_init(sbd_grid_assembler* a) {
  memset(a, 0, sizeof *a);
}

/* Joins sequence `seq`, starting it (and dropping an incomplete other one)
 * when needed. Rejects frames of the grid that completed last. */
static sbd_result join_sequence(sbd_grid_assembler* a, uint8_t seq) {
  if (a->active && work_grid(a)->seq == seq) return SBD_ACCEPTED;
  if (a->have_done && a->buf[a->done_idx].seq == seq) return SBD_REJECT_GRID_SEQUENCE;
  if (a->active) a->dropped++;
  reset_sequence(a);
  a->active = 1;
  work_grid(a)->seq = seq;
  return SBD_ACCEPTED;
}

static sbd_result maybe_complete(sbd_grid_assembler* a, uint32_t now) {
  if (!a->have_header || a->frames_received != a->frames_expected) return SBD_ACCEPTED;
  work_grid(a)->completed_at = now;
  a->done_idx ^= 1u;
  a->have_done = 1;
  a->completed++;
  reset_sequence(a);
  return SBD_GRID_COMPLETE;
}

sbd_result sbd_grid_on_header(sbd_grid_assembler* a, const uint8_t* data, uint32_t now) {
  const uint8_t rows = data[SBP_GH_OFF_ROWS];
  const uint8_t cols = data[SBP_GH_OFF_COLS];
  const uint8_t format = data[SBP_GH_OFF_FORMAT];
  const unsigned bits = format & 0x0Fu;
  const unsigned layout = (format >> 4) & 0x03u;
  const unsigned kind = (format >> 6) & 0x03u;
  const uint32_t cells = (uint32_t)rows * cols;
  uint32_t frames;
  sbd_grid* g;
  sbd_result r;

  if (rows == 0 || cols == 0 || bits != SBP_GRID_CELL_BITS || layout > SBP_GRID_LAYOUT_FD ||
      kind > SBP_GRID_KIND_GROUND || cells > SBD_GRID_MAX_CELLS)
    return SBD_REJECT_FIELD;
  frames = sbp_grid_data_frames(cells, layout);
  if (frames > SBP_GRID_MAX_FRAMES) return SBD_REJECT_FIELD;

  r = join_sequence(a, data[SBP_GH_OFF_SEQ]);
  if (r != SBD_ACCEPTED) return r;
  if (a->have_header) return SBD_REJECT_GRID_SEQUENCE; /* second header of one sequence */
  if (a->frames_received > 0 && (a->data_layout != layout || a->index_end > frames)) {
    /* The data frames seen so far cannot belong to this header. */
    a->dropped++;
    reset_sequence(a);
    return SBD_REJECT_GRID_SEQUENCE;
  }
  g = work_grid(a);
  g->rows = rows;
  g->cols = cols;
  g->kind = (uint8_t)kind;
  g->layout = (uint8_t)layout;
  g->source_frame = sbp_get_u16(data + SBP_GH_OFF_SOURCE_FRAME);
  a->have_header = 1;
  a->frames_expected = (uint16_t)frames;
  return maybe_complete(a, now);
}

sbd_result sbd_grid_on_data(sbd_grid_assembler* a, unsigned layout, const uint8_t* data, uint32_t now) {
  const unsigned index = data[SBP_GD_OFF_INDEX];
  const uint32_t bytes_per_frame =
      (layout == SBP_GRID_LAYOUT_FD ? SBP_GD_CELLS_FD : SBP_GD_CELLS_CLASSIC) / 2u;
  const uint32_t offset = index * bytes_per_frame;
  uint32_t n;
  sbd_result r;

  r = join_sequence(a, data[SBP_GD_OFF_SEQ]);
  if (r != SBD_ACCEPTED) return r;
  if (a->have_header) {
    if (layout != work_grid(a)->layout || index >= a->frames_expected) return SBD_REJECT_GRID_SEQUENCE;
  } else {
    if (a->frames_received > 0 && layout != a->data_layout) return SBD_REJECT_GRID_SEQUENCE;
    if (offset >= SBD_GRID_MAX_BYTES) return SBD_REJECT_GRID_SEQUENCE; /* no header could fit it */
  }
  if (a->received[index >> 3] & (1u << (index & 7u))) return SBD_REJECT_GRID_SEQUENCE; /* duplicate */

  n = SBD_GRID_MAX_BYTES - offset;
  if (n > bytes_per_frame) n = bytes_per_frame;
  memcpy(work_grid(a)->cells + offset, data + SBP_GD_OFF_CELLS, n);
  a->received[index >> 3] = (uint8_t)(a->received[index >> 3] | (1u << (index & 7u)));
  a->frames_received++;
  a->data_layout = (uint8_t)layout;
  if (index + 1u > a->index_end) a->index_end = (uint16_t)(index + 1u);
  return maybe_complete(a, now);
}

const sbd_grid* sbd_grid_last(const sbd_grid_assembler* a) {
  return a->have_done ? &a->buf[a->done_idx] : (const sbd_grid*)0;
}

uint8_t sbd_grid_cell(const sbd_grid* g, unsigned row, unsigned col) {
  unsigned i;
  if (row >= g->rows || col >= g->cols) return SBP_CELL_INVALID;
  i = row * g->cols + col;
  return (uint8_t)(((unsigned)g->cells[i >> 1] >> ((i & 1u) * 4u)) & 0x0Fu);
}
