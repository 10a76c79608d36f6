// Grid reassembly in the decoder: order, sequences, duplicates, layouts.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "sbd_decoder.h"
#include "synet_bridge/messages.h"
#include "test_util.h"

namespace synet::can {
namespace {

using test::feed;

std::vector<uint8_t> pattern(int rows, int cols, int salt) {
  std::vector<uint8_t> v(static_cast<size_t>(rows * cols));
  for (int i = 0; i < rows * cols; ++i) v[static_cast<size_t>(i)] = static_cast<uint8_t>((i * 7 + salt) % 16);
  return v;
}

std::vector<CanFrame> grid_frames(int rows, int cols, GridLayout layout, uint8_t seq, const std::vector<uint8_t>& cells,
                                  uint16_t source = 9, GridKind kind = GridKind::kImage) {
  std::vector<CanFrame> out(grid_frame_count(static_cast<uint8_t>(rows), static_cast<uint8_t>(cols), layout));
  GridMessage g{static_cast<uint8_t>(rows), static_cast<uint8_t>(cols), kind, source, cells};
  auto n = encode_grid(g, layout, seq, out);
  EXPECT_TRUE(n.ok()) << n.status().to_string();
  return out;
}

class GridTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sbd_config cfg;
    sbd_config_default(&cfg);
    ASSERT_EQ(sbd_init(&dec, &cfg), 0);
  }
  // Seals in the order given (the transmit order) and feeds.
  std::vector<sbd_result> send(const std::vector<CanFrame>& frames) {
    std::vector<sbd_result> r;
    for (CanFrame f : frames) {
      sealer.seal(f);
      sealer.advance(f.id);
      r.push_back(feed(dec, f, now++));
    }
    return r;
  }
  void expect_grid(int rows, int cols, const std::vector<uint8_t>& cells, uint8_t seq) {
    const sbd_grid* g = sbd_last_grid(&dec);
    ASSERT_NE(g, nullptr);
    EXPECT_EQ(g->rows, rows);
    EXPECT_EQ(g->cols, cols);
    EXPECT_EQ(g->seq, seq);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        ASSERT_EQ(sbd_grid_cell(g, static_cast<unsigned>(r), static_cast<unsigned>(c)), cells[static_cast<size_t>(r * cols + c)])
            << r << "," << c;
  }

  sbd_decoder dec;
  FrameSealer sealer;
  uint32_t now = 0;
};

TEST_F(GridTest, InOrderClassic) {
  const auto cells = pattern(16, 16, 1);
  const auto frames = grid_frames(16, 16, GridLayout::kClassic, 4, cells);
  ASSERT_EQ(frames.size(), 33u);
  const auto r = send(frames);
  for (size_t i = 0; i + 1 < r.size(); ++i) EXPECT_EQ(r[i], SBD_ACCEPTED) << i;
  EXPECT_EQ(r.back(), SBD_GRID_COMPLETE);
  expect_grid(16, 16, cells, 4);
  const sbd_grid* g = sbd_last_grid(&dec);
  EXPECT_EQ(g->source_frame, 9);
  EXPECT_EQ(g->layout, SBP_GRID_LAYOUT_CLASSIC);
  EXPECT_EQ(g->kind, SBP_GRID_KIND_IMAGE);
  EXPECT_EQ(sbd_get_stats(&dec)->grids_completed, 1u);
}

TEST_F(GridTest, ShuffledOrderHeaderAnywhere) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const int rows = 1 + static_cast<int>(rng() % 40), cols = 1 + static_cast<int>(rng() % 40);
    const GridLayout layout = trial % 2 ? GridLayout::kFd : GridLayout::kClassic;
    if (rows * cols > static_cast<int>(SBD_GRID_MAX_CELLS)) continue;
    const auto cells = pattern(rows, cols, trial);
    auto frames = grid_frames(rows, cols, layout, static_cast<uint8_t>(trial), cells, 0, GridKind::kGround);
    std::shuffle(frames.begin(), frames.end(), rng);
    const auto r = send(frames);
    ASSERT_EQ(r.back(), SBD_GRID_COMPLETE) << rows << "x" << cols << " trial " << trial;
    expect_grid(rows, cols, cells, static_cast<uint8_t>(trial));
    EXPECT_EQ(sbd_last_grid(&dec)->kind, SBP_GRID_KIND_GROUND);
  }
}

TEST_F(GridTest, NewSequenceDropsTheIncompleteOne) {
  const auto a = pattern(8, 8, 1), b = pattern(8, 8, 2);
  auto first = grid_frames(8, 8, GridLayout::kClassic, 1, a);
  first.pop_back();  // one data frame lost
  send(first);
  EXPECT_EQ(sbd_last_grid(&dec), nullptr);
  const auto r = send(grid_frames(8, 8, GridLayout::kClassic, 2, b));
  EXPECT_EQ(r.back(), SBD_GRID_COMPLETE);
  expect_grid(8, 8, b, 2);
  EXPECT_EQ(sbd_get_stats(&dec)->grids_dropped, 1u);
  EXPECT_EQ(sbd_get_stats(&dec)->grids_completed, 1u);
}

TEST_F(GridTest, LastGridStaysReadableWhileTheNextAssembles) {
  const auto a = pattern(5, 9, 3), b = pattern(5, 9, 4);
  send(grid_frames(5, 9, GridLayout::kClassic, 1, a));
  auto next = grid_frames(5, 9, GridLayout::kClassic, 2, b);
  next.pop_back();
  send(next);
  expect_grid(5, 9, a, 1);
}

TEST_F(GridTest, DuplicatesLateFramesAndOutOfRangeIndicesAreRejected) {
  const auto cells = pattern(4, 4, 0);  // 2 data frames
  auto frames = grid_frames(4, 4, GridLayout::kClassic, 7, cells);
  EXPECT_EQ(send({frames[0], frames[1]}), (std::vector<sbd_result>{SBD_ACCEPTED, SBD_ACCEPTED}));
  EXPECT_EQ(send({frames[1]}).back(), SBD_REJECT_GRID_SEQUENCE);  // duplicate index
  EXPECT_EQ(send({frames[0]}).back(), SBD_REJECT_GRID_SEQUENCE);  // second header
  CanFrame beyond = frames[2];
  beyond.data[SBP_GD_OFF_INDEX] = 2;  // header says 2 data frames: 0 and 1
  EXPECT_EQ(send({beyond}).back(), SBD_REJECT_GRID_SEQUENCE);
  EXPECT_EQ(send({frames[2]}).back(), SBD_GRID_COMPLETE);
  EXPECT_EQ(send({frames[2]}).back(), SBD_REJECT_GRID_SEQUENCE);  // late frame of the completed grid
  EXPECT_EQ(send({frames[0]}).back(), SBD_REJECT_GRID_SEQUENCE);
  expect_grid(4, 4, cells, 7);
}

TEST_F(GridTest, DataBeforeHeaderThatDoesNotFitIsDropped) {
  const auto cells = pattern(4, 4, 0);
  auto frames = grid_frames(4, 4, GridLayout::kClassic, 3, cells);
  CanFrame far = frames[1];
  far.data[SBP_GD_OFF_INDEX] = 9;  // no 4x4 header can have index 9
  EXPECT_EQ(send({far}).back(), SBD_ACCEPTED);
  EXPECT_EQ(send({frames[0]}).back(), SBD_REJECT_GRID_SEQUENCE);
  EXPECT_EQ(sbd_get_stats(&dec)->grids_dropped, 1u);
  // Index whose offset lies past the buffer: no header could use it.
  std::vector<CanFrame> fd = grid_frames(40, 40, GridLayout::kFd, 5, pattern(40, 40, 1));
  CanFrame fd_far = fd[1];
  fd_far.data[SBP_GD_OFF_INDEX] = 200;  // 200 * 60 bytes > SBD_GRID_MAX_BYTES
  EXPECT_EQ(send({fd_far}).back(), SBD_REJECT_GRID_SEQUENCE);
}

TEST_F(GridTest, LayoutsMayNotMix) {
  const auto cells = pattern(4, 4, 0);
  auto classic = grid_frames(4, 4, GridLayout::kClassic, 3, cells);
  auto fd = grid_frames(4, 4, GridLayout::kFd, 3, cells);
  EXPECT_EQ(send({classic[0]}).back(), SBD_ACCEPTED);
  EXPECT_EQ(send({fd[1]}).back(), SBD_REJECT_GRID_SEQUENCE);  // header says classic
  // Data first, then a header of the other layout: the sequence is dropped.
  auto classic2 = grid_frames(4, 4, GridLayout::kClassic, 4, cells);
  auto fd2 = grid_frames(4, 4, GridLayout::kFd, 4, cells);
  EXPECT_EQ(send({classic2[1]}).back(), SBD_ACCEPTED);
  EXPECT_EQ(send({fd2[1]}).back(), SBD_REJECT_GRID_SEQUENCE);
  EXPECT_EQ(send({fd2[0]}).back(), SBD_REJECT_GRID_SEQUENCE);
}

TEST_F(GridTest, HeaderFieldsAreChecked) {
  auto frames = grid_frames(4, 4, GridLayout::kClassic, 3, pattern(4, 4, 0));
  auto with = [&](size_t off, uint8_t v) {
    CanFrame f = frames[0];
    f.data[off] = v;
    return send({f}).back();
  };
  EXPECT_EQ(with(SBP_GH_OFF_ROWS, 0), SBD_REJECT_FIELD);
  EXPECT_EQ(with(SBP_GH_OFF_COLS, 0), SBD_REJECT_FIELD);
  EXPECT_EQ(with(SBP_GH_OFF_FORMAT, SBP_GRID_FORMAT(0, 0) + 1), SBD_REJECT_FIELD);  // 5-bit cells
  EXPECT_EQ(with(SBP_GH_OFF_FORMAT, 0x24), SBD_REJECT_FIELD);                      // layout 2
  EXPECT_EQ(with(SBP_GH_OFF_FORMAT, 0x84), SBD_REJECT_FIELD);                      // kind 2
  CanFrame big = frames[0];
  big.data[SBP_GH_OFF_ROWS] = 255;
  big.data[SBP_GH_OFF_COLS] = 255;  // more cells than SBD_GRID_MAX_CELLS
  EXPECT_EQ(send({big}).back(), SBD_REJECT_FIELD);
  CanFrame classic_max = frames[0];
  classic_max.data[SBP_GH_OFF_ROWS] = 64;
  classic_max.data[SBP_GH_OFF_COLS] = 40;  // 2560 cells = 320 classic frames > 256
  EXPECT_EQ(send({classic_max}).back(), SBD_REJECT_FIELD);
}

TEST_F(GridTest, LargestGrids) {
  // 64x32 classic = 256 data frames (the index limit); 64x64 FD = 35 frames.
  const auto a = pattern(64, 32, 5);
  EXPECT_EQ(send(grid_frames(64, 32, GridLayout::kClassic, 1, a)).back(), SBD_GRID_COMPLETE);
  expect_grid(64, 32, a, 1);
  const auto b = pattern(64, 64, 6);
  EXPECT_EQ(send(grid_frames(64, 64, GridLayout::kFd, 2, b)).back(), SBD_GRID_COMPLETE);
  expect_grid(64, 64, b, 2);
  EXPECT_EQ(sbd_grid_cell(sbd_last_grid(&dec), 64, 0), SBP_CELL_INVALID);  // out of range
}

}  // namespace
}  // namespace synet::can
