// Fault injection for `synet run --inject`, so the safety reactions can be
// tested on the real pipeline instead of only in unit tests:
//   camera-stall@F:MS   the source blocks MS milliseconds before frame F
//                       (the loop's camera timeout must fire: STOP, no view)
//   slow@F:MS           the loop stalls MS milliseconds after inferring frame F
//                       (a missed deadline: STOP until healthy again)
// Frames are numbered from 1 in capture order, as everywhere in `synet run`.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "frame_source.h"
#include "synet/status.h"

namespace synet::app {

struct InjectedFault {
  enum Kind { kCameraStall, kSlowFrame } kind = kCameraStall;
  uint64_t frame = 0;
  int ms = 0;
};

// Parses one --inject value.
Expected<InjectedFault> parse_injected_fault(const std::string& spec);

// Wraps a source so that it stalls before the frames the camera-stall faults name.
std::unique_ptr<FrameSource> inject_camera_stalls(std::unique_ptr<FrameSource> src, std::vector<InjectedFault> faults);

// Milliseconds the loop must stall after frame `seq` (0 = none).
int injected_slowdown_ms(const std::vector<InjectedFault>& faults, uint64_t seq);

}  // namespace synet::app
