%YAML:1.0
# robot.yaml for the bundled demo model on the bundled sample (a fixed camera
# over a plaza, so an image-space grid and corridor; no ground projection).
# The grid levels are this model's: its scores are cosines to the positive
# center that sit lower than the generic defaults (0.2 / 0.8) assume, so the
# defaults call everything blocked. On the sample, levels from (-0.5, 0.1) to
# (-0.1, 0.5) all give GO on the clear frames and STOP once walkers enter the
# corridor; this is the middle of that range. Chosen on the demo sample
# itself: a demo setting, not a validated field threshold.
model_id: 1
heartbeat_hz: 20
safety: {frame_budget_ms: 100, camera_timeout_ms: 500, healthy_frames: 3}
grid: {rows: 12, cols: 16, score_blocked: -0.3, score_free: 0.3}
corridor: {image_col_lo: 0.3, image_col_hi: 0.7, image_rows_from_bottom: 0.4, blocked_below: 6, clear_at_least: 9}
