#include "fault_injection.h"

#include <chrono>
#include <cstdio>
#include <thread>

namespace synet::app {

namespace {

class StallingSource final : public FrameSource {
 public:
  StallingSource(std::unique_ptr<FrameSource> src, std::vector<InjectedFault> faults)
      : src_(std::move(src)), faults_(std::move(faults)) {}

  ReadResult read(cv::Mat* frame, std::string* error) override {
    ++next_;  // the sequence number this read produces if it succeeds
    for (const InjectedFault& f : faults_)
      if (f.kind == InjectedFault::kCameraStall && f.frame == next_)
        std::this_thread::sleep_for(std::chrono::milliseconds(f.ms));
    const ReadResult r = src_->read(frame, error);
    if (r != ReadResult::kFrame) --next_;
    return r;
  }
  std::string describe() const override { return src_->describe() + " (with injected camera stalls)"; }
  double fps() const override { return src_->fps(); }
  bool is_live() const override { return src_->is_live(); }

 private:
  std::unique_ptr<FrameSource> src_;
  std::vector<InjectedFault> faults_;
  uint64_t next_ = 0;
};

}  // namespace

Expected<InjectedFault> parse_injected_fault(const std::string& spec) {
  InjectedFault f;
  const size_t at = spec.find('@');
  const std::string kind = spec.substr(0, at);
  if (kind == "camera-stall")
    f.kind = InjectedFault::kCameraStall;
  else if (kind == "slow")
    f.kind = InjectedFault::kSlowFrame;
  else
    return InvalidArgument("--inject '" + spec + "': unknown fault '" + kind + "' (known: camera-stall, slow)");
  unsigned long long frame = 0;
  int ms = 0;
  char extra = 0;
  if (at == std::string::npos ||
      std::sscanf(spec.c_str() + at + 1, "%llu:%d%c", &frame, &ms, &extra) != 2 || frame < 1 || ms < 1 || ms > 600000)
    return InvalidArgument("--inject '" + spec + "': expected KIND@FRAME:MS, e.g. camera-stall@20:1500");
  f.frame = frame;
  f.ms = ms;
  return f;
}

std::unique_ptr<FrameSource> inject_camera_stalls(std::unique_ptr<FrameSource> src, std::vector<InjectedFault> faults) {
  std::erase_if(faults, [](const InjectedFault& f) { return f.kind != InjectedFault::kCameraStall; });
  if (faults.empty()) return src;
  return std::make_unique<StallingSource>(std::move(src), std::move(faults));
}

int injected_slowdown_ms(const std::vector<InjectedFault>& faults, uint64_t seq) {
  int ms = 0;
  for (const InjectedFault& f : faults)
    if (f.kind == InjectedFault::kSlowFrame && f.frame == seq) ms += f.ms;
  return ms;
}

}  // namespace synet::app
