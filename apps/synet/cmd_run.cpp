// `synet run`: the product's main job. Frames in (camera, video, folder,
// GStreamer), traversability out: preprocess -> inference -> score map ->
// grid -> corridor STOP decision -> the decision output (CAN or a log),
// supervised by the safety monitor. Capture runs on its own thread and only
// the newest frame is processed.
#include <atomic>
#include <filesystem>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>
#include <unistd.h>

#include "capture_thread.h"
#include "cli.h"
#include "commands.h"
#include "decision_output_factory.h"
#include "fault_injection.h"
#include "frame_source.h"
#include "model_source.h"
#include "overlay.h"
#include "preprocess.h"
#include "realtime.h"
#include "run_config.h"
#include "safety_monitor.h"
#include "score_map.h"
#include "stage_timer.h"
#include "stop_decision.h"

namespace synet::cli {

namespace {

std::atomic<bool> g_interrupted{false};
void on_signal(int) { g_interrupted.store(true); }

double ms_since(app::SteadyClock::time_point t) {
  return std::chrono::duration<double, std::milli>(app::SteadyClock::now() - t).count();
}

}  // namespace

int cmd_run(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--model", "-m", true, false, "model (.synet or .onnx) whose output is the score map (or features)"},
      {"--source", "-s", true, false, "camera index, video file, image folder or GStreamer pipeline"},
      {"--can", "", true, false, "IFACE (SocketCAN), log:FILE (candump log) or stdout (one line per frame)"},
      {"--config", "-c", true, false, "robot.yaml: camera, grid, corridor, deadlines, real-time options"},
      {"--threads", "-t", true, false, "inference threads (default 1)"},
      {"--isa", "", true, false, "kernel set (default: best for this CPU)"},
      {"--max-frames", "", true, false, "stop after this many processed frames"},
      {"--fps", "", true, false, "pace for folders and video files (default 10; 0 = as fast as possible)"},
      {"--loop", "", false, false, "restart folders and video files at the end"},
      {"--no-status", "", false, false, "no live status line"},
      {"--save-overlay", "", true, false, "write each frame's heat overlay (grid, corridor, STOP) as DIR/frame_NNNNNN.jpg"},
      {"--overlay-every", "", true, false, "with --save-overlay: every Nth frame (default 1)"},
      {"--show", "", false, false, "show the overlay in a window (needs a display)"},
      {"--inject", "", true, true,
       "test the safety reactions: camera-stall@FRAME:MS (source blocks before FRAME) or slow@FRAME:MS (loop stalls "
       "after inferring FRAME)"},
      {"--frame-log", "", true, false, "append one line per frame (capture and publish wall-clock times, decision) to FILE"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet run: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf(
        "usage: synet run --model M --source SRC --can IFACE|log:FILE|stdout [--config robot.yaml]\n\n"
        "Frames -> traversability score map -> grid -> STOP decision -> CAN. A missed deadline, a stalled\n"
        "camera, a NaN output or an internal error forces STOP until the loop is healthy for N frames.\n\n%s",
        format_flags(flags).c_str());
    return 0;
  }
  if (!args.has("--model") || !args.has("--source") || !args.has("--can")) {
    std::fprintf(stderr, "synet run: --model, --source and --can are required (see --help)\n");
    return 2;
  }
  auto fail = [](const char* what, const Status& st) {
    std::fprintf(stderr, "synet run: %s: %s\n", what, st.to_string().c_str());
    return 1;
  };

  std::vector<app::InjectedFault> faults;
  for (const std::string& inject : args.all("--inject")) {
    auto f = app::parse_injected_fault(inject);
    if (!f.ok()) return fail("--inject", f.status());
    faults.push_back(*f);
  }
  auto cfg = app::load_run_config(args.has("--config") ? args.get("--config") : "");
  if (!cfg.ok()) return fail("config", cfg.status());
  auto model = load_model_any(args.get("--model"), {});
  if (!model.ok()) return fail("model", model.status());
  SessionOptions so;
  if (args.has("--threads")) so.num_threads = std::atoi(args.get("--threads").c_str());
  if (args.has("--isa")) so.isa = args.get("--isa");
  auto session = Session::create(*model, so);
  if (!session.ok()) return fail("session", session.status());
  auto spec = app::preprocess_from_model(**model);
  if (!spec.ok()) return fail("model input", spec.status());
  const TensorDesc in_desc = (*model)->inputs()[0];
  const TensorDesc out_desc = (*model)->outputs()[0];
  auto in_view = (*session)->input(in_desc.name);
  auto out_view = (*session)->output(out_desc.name);
  if (!in_view.ok() || !out_view.ok()) return fail("session", in_view.ok() ? out_view.status() : in_view.status());
  auto mapper = app::ScoreMapper::create(out_desc.shape, cfg->prototype);
  if (!mapper.ok()) return fail("model output", mapper.status());

  app::SourceOptions src_opt;
  if (args.has("--fps")) src_opt.folder_fps = std::atof(args.get("--fps").c_str());
  src_opt.loop = args.has("--loop");
  auto source = app::open_frame_source(args.get("--source"), src_opt);
  if (!source.ok()) return fail("source", source.status());
  *source = app::inject_camera_stalls(std::move(*source), faults);
  auto output = app::open_decision_output(args.get("--can"), *cfg);
  if (!output.ok()) return fail("output", output.status());

  // Grid and corridor: on the ground when the config has a camera, else in the image.
  const bool ground = cfg->has_camera;
  std::unique_ptr<bridge::GroundGridSampler> sampler;
  if (ground) sampler = std::make_unique<bridge::GroundGridSampler>(cfg->camera, cfg->ground_grid, mapper->rows(), mapper->cols());
  const bridge::CorridorMask corridor =
      ground ? bridge::ground_corridor(cfg->ground_grid, cfg->corridor)
             : bridge::image_corridor(cfg->image_grid.rows, cfg->image_grid.cols, cfg->corridor);
  bridge::StopLogic stop_logic(cfg->corridor);
  bridge::SafetyMonitor safety(cfg->safety);
  bridge::Grid grid;
  app::Preprocessor pre(*spec);
  app::StageTimer timer;

  for (const std::string& w : {app::pin_current_thread(cfg->realtime.cpu), app::set_fifo_priority(cfg->realtime.priority),
                               cfg->realtime.mlockall ? app::lock_memory() : std::string()})
    if (!w.empty()) std::fprintf(stderr, "synet run: warning: %s\n", w.c_str());

  std::fprintf(stderr, "synet run: %s -> %s (%s, %s grid, corridor %d cells), output %s\n", (*source)->describe().c_str(),
               args.get("--model").c_str(), (*session)->isa(), ground ? "ground" : "image", corridor.count(),
               args.get("--can").c_str());
  std::fprintf(stderr, "synet run: preprocessing %s; budget %.1f ms/frame\n", spec->describe().c_str(),
               cfg->safety.frame_budget_ms);

  const std::string overlay_dir = args.get("--save-overlay");
  const long overlay_every = std::max(1L, std::atol(args.get("--overlay-every", "1").c_str()));
  bool show = args.has("--show");
  if (!overlay_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(overlay_dir, ec);
    if (ec) return fail("--save-overlay", IoError("cannot create '" + overlay_dir + "': " + ec.message()));
  }
  if (show && std::getenv("DISPLAY") == nullptr && std::getenv("WAYLAND_DISPLAY") == nullptr) {
    std::fprintf(stderr, "synet run: warning: --show needs a display (DISPLAY is not set); not showing\n");
    show = false;
  }
  cv::Mat overlay;
  // Wall-clock times, so a frame can be matched with what a CAN listener saw.
  std::FILE* frame_log = nullptr;
  if (args.has("--frame-log")) {
    frame_log = std::fopen(args.get("--frame-log").c_str(), "a");
    if (frame_log == nullptr) return fail("--frame-log", IoError("cannot open '" + args.get("--frame-log") + "' for writing"));
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  // Files replayed with --fps 0 are processed frame by frame; a paced file or a
  // camera hands on only the newest frame.
  const bool lossless = !(*source)->is_live() && src_opt.folder_fps <= 0;
  app::CaptureThread capture(std::move(*source), lossless);
  capture.start();
  const long max_frames = args.has("--max-frames") ? std::atol(args.get("--max-frames").c_str()) : -1;
  const bool status_line = !args.has("--no-status") && isatty(STDERR_FILENO) != 0;
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(cfg->safety.camera_timeout_ms));
  app::Frame frame;
  uint64_t last_seq = 0, processed = 0, stops = 0, publish_errors = 0;
  int exit_code = 0;
  while (!g_interrupted.load() && (max_frames < 0 || static_cast<long>(processed) < max_frames)) {
    const auto wait_start = app::SteadyClock::now();
    const app::WaitResult w = capture.wait_newest(last_seq, timeout, &frame);
    if (w == app::WaitResult::kEnd) break;
    safety.set_external((*output)->output_faults());
    if (w == app::WaitResult::kTimeout) {
      safety.on_camera(true);
      app::Decision d;
      d.frame = last_seq;
      d.stop = true;
      d.reason = bridge::StopReason::kNoView;
      d.fault_bits = safety.fault_bits();
      d.deadline_misses = safety.deadline_misses();
      if (!(*output)->publish(d).ok()) ++publish_errors;
      std::fprintf(stderr, "\nsynet run: no frame for %.0f ms (%s): STOP\n", cfg->safety.camera_timeout_ms,
                   capture.last_error().empty() ? "camera stalled" : capture.last_error().c_str());
      continue;
    }
    timer.record(app::kStageWait, ms_since(wait_start));
    last_seq = frame.seq;
    auto t = app::SteadyClock::now();
    Status st = pre.run(frame.image, in_view->data<float>());
    timer.record(app::kStagePreprocess, ms_since(t));
    t = app::SteadyClock::now();
    if (st.ok()) st = (*session)->run();
    timer.record(app::kStageInference, ms_since(t));
    if (const int slow_ms = app::injected_slowdown_ms(faults, frame.seq); slow_ms > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(slow_ms));
    t = app::SteadyClock::now();
    bool finite = false;
    bridge::StopDecision sd;
    if (st.ok()) {
      finite = mapper->compute(out_view->data<float>());
      const bridge::ScoreMapView map{mapper->map(), mapper->rows(), mapper->cols()};
      if (ground)
        sampler->fill(map, &grid);
      else
        bridge::make_image_grid(map, cfg->image_grid, &grid);
      sd = stop_logic.update(grid, corridor);
    }
    timer.record(app::kStageGrid, ms_since(t));
    bridge::FrameReport rep;
    rep.latency_ms = ms_since(frame.stamp);
    rep.output_finite = finite;
    rep.internal_error = !st.ok();
    safety.on_frame(rep);
    if (!st.ok()) std::fprintf(stderr, "\nsynet run: frame %llu: %s\n", static_cast<unsigned long long>(frame.seq), st.to_string().c_str());
    app::Decision d;
    d.frame = frame.seq;
    d.stop = sd.stop || safety.force_stop();
    d.reason = sd.stop ? sd.reason : (safety.force_stop() ? bridge::StopReason::kHolding : bridge::StopReason::kClear);
    d.fault_bits = safety.fault_bits();
    d.nearest_m = sd.nearest_m;
    d.latency_ms = rep.latency_ms;
    d.deadline_misses = safety.deadline_misses();
    d.grid = st.ok() ? &grid : nullptr;
    t = app::SteadyClock::now();
    if (!(*output)->publish(d).ok()) ++publish_errors;
    timer.record(app::kStagePublish, ms_since(t));
    timer.record(app::kStageTotal, ms_since(frame.stamp));
    ++processed;
    stops += d.stop;
    if (frame_log != nullptr) {
      const auto now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                              std::chrono::system_clock::now().time_since_epoch()).count();
      std::fprintf(frame_log, "frame %llu capture_realtime=%.6f publish_realtime=%.6f stop=%d reason=%s latency_ms=%.2f faults=0x%02x\n",
                   static_cast<unsigned long long>(frame.seq), frame.wall_us / 1e6, now_us / 1e6, d.stop ? 1 : 0,
                   bridge::stop_reason_name(d.reason), d.latency_ms, d.fault_bits);
      std::fflush(frame_log);
    }
    // Pictures are drawn after the decision went out, so they never delay it.
    if ((!overlay_dir.empty() && processed % static_cast<uint64_t>(overlay_every) == 0) || show) {
      app::OverlayInput oi;
      oi.frame = &frame.image;
      oi.scores = {mapper->map(), mapper->rows(), mapper->cols()};
      oi.grid = d.grid;
      oi.corridor = &corridor;
      oi.ground_grid = ground;
      oi.stop = d.stop;
      oi.reason = bridge::stop_reason_name(d.reason);
      oi.faults = d.fault_bits;
      oi.latency_ms = d.latency_ms;
      oi.frame_index = frame.seq;
      app::draw_overlay(oi, &overlay);
      if (!overlay_dir.empty()) {
        char name[64];
        std::snprintf(name, sizeof name, "/frame_%06llu.jpg", static_cast<unsigned long long>(frame.seq));
        if (!app::write_image(overlay_dir + name, overlay))
          std::fprintf(stderr, "\nsynet run: cannot write %s%s\n", overlay_dir.c_str(), name);
      }
      if (show) app::show_image("synet run", overlay);
    }
    if (status_line)
      std::fprintf(stderr, "\r frame %6llu  %s %-8s  %6.1f ms  dropped %llu  misses %u  faults 0x%02x   ",
                   static_cast<unsigned long long>(frame.seq), d.stop ? "STOP" : "go  ", bridge::stop_reason_name(d.reason),
                   d.latency_ms, static_cast<unsigned long long>(capture.dropped()), d.deadline_misses, d.fault_bits);
  }
  capture.stop();
  (*output)->close();
  if (frame_log != nullptr) std::fclose(frame_log);
  if (status_line) std::fprintf(stderr, "\n");
  std::fprintf(stderr,
               "synet run: %llu frames processed, %llu captured, %llu dropped (newer frame arrived), %llu unreadable, "
               "%llu STOP frames, %u deadline misses, %llu publish errors\n%s",
               static_cast<unsigned long long>(processed), static_cast<unsigned long long>(capture.captured()),
               static_cast<unsigned long long>(capture.dropped()), static_cast<unsigned long long>(capture.read_errors()),
               static_cast<unsigned long long>(stops), safety.deadline_misses(), static_cast<unsigned long long>(publish_errors),
               timer.table().c_str());
  return exit_code;
}

}  // namespace synet::cli
