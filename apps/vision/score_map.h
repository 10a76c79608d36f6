// The traversability score map from a model's output. Either the model
// computes it (output [1,1,H,W], [1,H,W] or [H,W]: the cosine to its
// positive center) or it outputs features [1,C,H,W] and the pipeline scores
// each pixel by cosine similarity to a prototype vector from the config.
#pragma once

#include <vector>

#include "synet/status.h"
#include "synet/tensor_types.h"

namespace synet::app {

class ScoreMapper {
 public:
  // Checks the output shape against the prototype (empty = model gives scores).
  static Expected<ScoreMapper> create(const Shape& output, std::vector<float> prototype);
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  // Fills the rows x cols map; false when any value is NaN / Inf (the
  // pipeline reports a bad-output fault). The map buffer is owned here.
  bool compute(const float* output);
  const float* map() const { return map_.data(); }

 private:
  int rows_ = 0, cols_ = 0, channels_ = 1;
  std::vector<float> prototype_;  // unit length
  std::vector<float> map_;
};

}  // namespace synet::app
