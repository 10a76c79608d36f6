# End-to-end checks of the `synet` program on the bundled model.
add_executable(npy_compare npy_compare.cpp)
target_link_libraries(npy_compare PRIVATE synet_npy)

set(BUNDLED ${PROJECT_SOURCE_DIR}/models/bundled)
set(EXPECT_FAIL ${CMAKE_CURRENT_SOURCE_DIR}/expect_failure.sh)
add_test(NAME cli_help COMMAND synet --help)
add_test(NAME cli_help_each COMMAND sh -c "for c in convert inspect infer bench run eval synth replay calibrate; do $<TARGET_FILE:synet> $c --help >/dev/null || exit 1; done")

add_test(NAME cli_convert_bundled COMMAND synet convert ${BUNDLED}/lort_tiny.onnx -o ${CMAKE_BINARY_DIR}/lort_tiny.synet)
set_tests_properties(cli_convert_bundled PROPERTIES FIXTURES_SETUP bundled_synet)
add_test(NAME cli_inspect_bundled COMMAND synet inspect ${CMAKE_BINARY_DIR}/lort_tiny.synet)
set_tests_properties(cli_inspect_bundled PROPERTIES FIXTURES_REQUIRED bundled_synet
  PASS_REGULAR_EXPRESSION "arena / bound")
foreach(src synet onnx)
  if(src STREQUAL "synet")
    set(model ${CMAKE_BINARY_DIR}/lort_tiny.synet)
  else()
    set(model ${BUNDLED}/lort_tiny.onnx)
  endif()
  set(dir ${CMAKE_BINARY_DIR}/cli_infer_${src})
  add_test(NAME cli_infer_bundled_${src}
    COMMAND sh -c "$<TARGET_FILE:synet> infer ${model} --input image=${BUNDLED}/lort_tiny_input.npy --output ${dir} --threads 2 && $<TARGET_FILE:npy_compare> ${dir}/score.npy ${BUNDLED}/lort_tiny_output.npy")
  set_tests_properties(cli_infer_bundled_${src} PROPERTIES FIXTURES_REQUIRED bundled_synet)
endforeach()
add_test(NAME cli_unknown_command COMMAND ${EXPECT_FAIL} "unknown command .frobnicate." $<TARGET_FILE:synet> frobnicate)
add_test(NAME cli_infer_missing_input COMMAND ${EXPECT_FAIL} "no data for input .image."
  $<TARGET_FILE:synet> infer ${BUNDLED}/lort_tiny.onnx --output ${CMAKE_BINARY_DIR}/cli_bad)
# Wrong input shape: a clear error and a non-zero exit.
add_test(NAME cli_infer_wrong_input COMMAND ${EXPECT_FAIL} "holds float32 1x1x30x40 but input .image. is float32 1x3x240x320"
  $<TARGET_FILE:synet> infer ${CMAKE_BINARY_DIR}/lort_tiny.synet --input image=${BUNDLED}/lort_tiny_output.npy --output ${CMAKE_BINARY_DIR}/cli_bad)
set_tests_properties(cli_infer_wrong_input PROPERTIES FIXTURES_REQUIRED bundled_synet)
# A corrupted deploy file: refused with a message.
add_test(NAME cli_inspect_corrupt COMMAND sh -c "head -c 1000 ${CMAKE_BINARY_DIR}/lort_tiny.synet > ${CMAKE_BINARY_DIR}/trunc.synet && ${EXPECT_FAIL} 'invalid model' $<TARGET_FILE:synet> inspect ${CMAKE_BINARY_DIR}/trunc.synet")
set_tests_properties(cli_inspect_corrupt PROPERTIES FIXTURES_REQUIRED bundled_synet)
set_tests_properties(cli_help cli_help_each cli_unknown_command cli_convert_bundled cli_inspect_bundled
  cli_infer_bundled_synet cli_infer_bundled_onnx cli_infer_wrong_input cli_infer_missing_input cli_inspect_corrupt PROPERTIES LABELS cli)
# `synet bench`: --json / --profile / --trace output shape, --compare without the other frameworks.
add_test(NAME cli_bench_outputs COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/bench_test.sh $<TARGET_FILE:synet>
  ${BUNDLED}/lort_tiny.onnx ${CMAKE_BINARY_DIR}/cli_bench)
set_tests_properties(cli_bench_outputs PROPERTIES LABELS cli)
# ONNX Runtime's own per-node profile (bench/ort: ort_bench.mjs --profile, ort_profile_table.mjs).
add_test(NAME cli_ort_profile_table COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/ort_profile_test.sh
  ${PROJECT_SOURCE_DIR}/bench/ort ${BUNDLED}/lort_tiny.onnx ${CMAKE_BINARY_DIR}/cli_ort_profile)
set_tests_properties(cli_ort_profile_table PROPERTIES LABELS cli SKIP_RETURN_CODE 77)

# synet run: the pipeline on the bundled model over generated frames (stdout
# output), and its refusals: missing source, bad config, wrong output.
set(RUN_DIR ${CMAKE_CURRENT_BINARY_DIR}/run_frames)
add_test(NAME cli_run_frames_stdout COMMAND sh -c
  "mkdir -p ${RUN_DIR} && for i in 1 2 3; do printf 'P6 64 48 255\\n' > ${RUN_DIR}/f$i.ppm && head -c 9216 /dev/urandom >> ${RUN_DIR}/f$i.ppm; done && \
   $<TARGET_FILE:synet> run -m ${BUNDLED}/lort_tiny.onnx -s ${RUN_DIR} --can stdout --fps 0 --no-status > ${RUN_DIR}/out.txt && \
   test $(grep -c '^frame ' ${RUN_DIR}/out.txt) -eq 3")
add_test(NAME cli_run_missing_source COMMAND sh ${EXPECT_FAIL} "not a camera index" $<TARGET_FILE:synet> run -m ${BUNDLED}/lort_tiny.onnx -s /nonexistent/x --can stdout)
add_test(NAME cli_run_bad_config COMMAND sh ${EXPECT_FAIL} "cannot read config" $<TARGET_FILE:synet> run -m ${BUNDLED}/lort_tiny.onnx -s ${RUN_DIR} --can stdout -c /nonexistent.yaml)
add_test(NAME cli_eval_needs_masks COMMAND sh ${EXPECT_FAIL} "no image had a usable mask" $<TARGET_FILE:synet> eval -m ${BUNDLED}/lort_tiny.onnx --images ${RUN_DIR} --masks /nonexistent)
set_tests_properties(cli_run_missing_source cli_run_bad_config cli_eval_needs_masks PROPERTIES DEPENDS cli_run_frames_stdout LABELS cli)
set_tests_properties(cli_run_frames_stdout PROPERTIES LABELS cli)

# synth -> eval round trip on the same generated frames with the bundled obstacle cutouts;
# the same seed must give byte-identical output.
set(SYNTH_DIR ${CMAKE_CURRENT_BINARY_DIR}/synth)
add_test(NAME cli_synth_eval COMMAND sh -c
  "rm -rf ${SYNTH_DIR} ${SYNTH_DIR}2 && \
   $<TARGET_FILE:synet> synth --images ${RUN_DIR} --objects ${CMAKE_SOURCE_DIR}/models/bundled/obstacles -o ${SYNTH_DIR} --seed 9 && \
   $<TARGET_FILE:synet> synth --images ${RUN_DIR} --objects ${CMAKE_SOURCE_DIR}/models/bundled/obstacles -o ${SYNTH_DIR}2 --seed 9 && \
   cmp ${SYNTH_DIR}/images/f1.png ${SYNTH_DIR}2/images/f1.png && cmp ${SYNTH_DIR}/objects/f2.png ${SYNTH_DIR}2/objects/f2.png && \
   $<TARGET_FILE:synet> eval -m ${BUNDLED}/lort_tiny.onnx --images ${SYNTH_DIR}/images --masks ${SYNTH_DIR}/masks \
     --objects ${SYNTH_DIR}/objects --json ${SYNTH_DIR}/m.json --pr-curve ${SYNTH_DIR}/pr.png --density ${SYNTH_DIR}/d.png \
     --fpr-plot ${SYNTH_DIR}/f.png && grep -q auroc ${SYNTH_DIR}/m.json && test -s ${SYNTH_DIR}/pr.png && test -s ${SYNTH_DIR}/f.png && \
   $<TARGET_FILE:synet> bench ${BUNDLED}/lort_tiny.onnx --runs 5 --plot ${SYNTH_DIR}/lat.png > /dev/null && test -s ${SYNTH_DIR}/lat.png")
set_tests_properties(cli_synth_eval PROPERTIES DEPENDS cli_run_frames_stdout LABELS cli)

# synet run -> candump log -> the controller sim (C99 decoder): every frame
# passes its CRC/counter checks and grids are reassembled (at --fps 0 a grid
# may be shed when the next one comes before it went out, by design).
add_test(NAME cli_run_can_log_to_controller COMMAND sh -c
  "$<TARGET_FILE:synet> run -m ${BUNDLED}/lort_tiny.onnx -s ${RUN_DIR} --can log:${RUN_DIR}/run.log --fps 0 --no-status && \
   $<TARGET_FILE:synet_controller_sim> --log ${RUN_DIR}/run.log > ${RUN_DIR}/sim.txt; cat ${RUN_DIR}/sim.txt; \
   grep -q 'rejected={}' ${RUN_DIR}/sim.txt && grep -Eq 'grids=[1-3] ' ${RUN_DIR}/sim.txt && grep -q 'reasons=obstacle' ${RUN_DIR}/sim.txt")
set_tests_properties(cli_run_can_log_to_controller PROPERTIES DEPENDS cli_run_frames_stdout LABELS cli)

# An obstacle enters the corridor (make_run_fixture.py: a colour model with a
# known answer, frames, robot.yaml): synet run -> candump log; the first
# obstacle STOP must carry the frame that first shows the box (21), the
# controller sim (C99 decoder) must accept every frame, and `synet replay`
# must read the log back with the same STOP.
set(SYNET_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch, torchvision and onnx (for exports)")
set(OBST_DIR ${CMAKE_CURRENT_BINARY_DIR}/obstacle_run)
add_test(NAME cli_run_obstacle_fixture COMMAND sh -c
  "rm -rf ${OBST_DIR} && ${SYNET_PYTHON} ${PROJECT_SOURCE_DIR}/firmware_bridge/tests/make_run_fixture.py ${OBST_DIR}")
set_tests_properties(cli_run_obstacle_fixture PROPERTIES FIXTURES_SETUP obstacle_run LABELS cli)
add_test(NAME cli_run_obstacle_stop_log COMMAND sh -c
  "cd ${OBST_DIR} && $<TARGET_FILE:synet> run -m color_features.onnx -s frames -c robot.yaml --can log:run.log --fps 50 --no-status \
     --frame-log frames.log && \
   grep -q '^frame 21 .* stop=1 reason=obstacle' frames.log && grep -q '^frame 20 .* stop=0' frames.log && \
   $<TARGET_FILE:synet> replay run.log > replay.txt && cat replay.txt && \
   grep -m1 'COMMAND STOP reasons=obstacle' replay.txt | grep -q 'source_frame=21 ' && \
   grep -q 'COMMAND GO' replay.txt && grep -q 'HEARTBEAT state=OK' replay.txt && grep -q 'rejected {}' replay.txt && \
   $<TARGET_FILE:synet_controller_sim> --log run.log --no-grids > sim.txt && cat sim.txt && \
   grep -q 'rejected={}' sim.txt && grep -q 'STOP why=command-stop .*reasons=obstacle source_frame=21 ' sim.txt")
set_tests_properties(cli_run_obstacle_stop_log PROPERTIES FIXTURES_REQUIRED obstacle_run LABELS cli)
# The same log decoded independently: python-can reads it, the DBC is parsed in Python.
add_test(NAME can.run_obstacle_log_dbc COMMAND sh -c
  "${SYNET_PYTHON} ${PROJECT_SOURCE_DIR}/firmware_bridge/tests/check_dbc_log.py ${PROJECT_SOURCE_DIR}/firmware_bridge/synet_bridge.dbc \
     ${OBST_DIR}/run.log --min-grids 20 --layout classic --expect-stop-from 21")
set_tests_properties(can.run_obstacle_log_dbc PROPERTIES FIXTURES_REQUIRED obstacle_run DEPENDS cli_run_obstacle_stop_log LABELS can)
# Refusals: a log that is not candump, a missing one.
add_test(NAME cli_replay_bad_log COMMAND sh -c
  "echo 'not a candump line' > ${CMAKE_CURRENT_BINARY_DIR}/bad.log && \
   sh ${EXPECT_FAIL} 'bad.log:1: candump line' $<TARGET_FILE:synet> replay ${CMAKE_CURRENT_BINARY_DIR}/bad.log && \
   sh ${EXPECT_FAIL} 'cannot open' $<TARGET_FILE:synet> replay /nonexistent.log")
set_tests_properties(cli_replay_bad_log PROPERTIES LABELS cli)

# Fault injection on the real pipeline: the camera stalls 500 ms before frame
# 10 (camera timeout 200 ms) and frame 20 takes 150 ms (budget 60 ms). Each
# must give STOP (no view; deadline miss) and GO again only after
# healthy_frames (3) good frames.
set(FAULT_DIR ${CMAKE_CURRENT_BINARY_DIR}/fault_run)
add_test(NAME cli_run_injected_faults_stop COMMAND sh -c
  "rm -rf ${FAULT_DIR} && ${SYNET_PYTHON} ${PROJECT_SOURCE_DIR}/firmware_bridge/tests/make_run_fixture.py ${FAULT_DIR} \
     --frames 30 --obstacle-from 1000 --budget-ms 60 --camera-timeout-ms 200 && cd ${FAULT_DIR} && \
   $<TARGET_FILE:synet> run -m color_features.onnx -s frames -c robot.yaml --can stdout --fps 0 --no-status \
     --inject camera-stall@10:500 --inject slow@20:150 > out.txt 2> err.txt; cat out.txt err.txt; \
   grep -q 'no frame for 200 ms (camera stalled): STOP' err.txt && \
   grep -q '^frame 9 STOP reason=no-view' out.txt && grep -q '^frame 10 STOP reason=holding' out.txt && \
   grep -q '^frame 12 GO' out.txt && grep -q '^frame 19 GO' out.txt && \
   grep -q '^frame 20 STOP .* misses=1 ' out.txt && grep -q '^frame 23 STOP' out.txt && grep -q '^frame 24 GO' out.txt && \
   grep -q '2 deadline misses' err.txt")
set_tests_properties(cli_run_injected_faults_stop PROPERTIES LABELS cli)
add_test(NAME cli_run_bad_inject COMMAND sh ${EXPECT_FAIL} "expected KIND@FRAME:MS"
  $<TARGET_FILE:synet> run -m ${OBST_DIR}/color_features.onnx -s ${OBST_DIR}/frames --can stdout --inject slow@x)
set_tests_properties(cli_run_bad_inject PROPERTIES FIXTURES_REQUIRED obstacle_run LABELS cli)
# The preprocessing block: from the ONNX metadata_props, overridden by convert --preprocess, shown by inspect.
add_test(NAME cli_convert_preprocess_block COMMAND sh -c
  "cd ${OBST_DIR} && $<TARGET_FILE:synet> inspect color_features.onnx | grep -q 'preprocess 64x48 stretch, RGB, x0.00392157, mean 0,0,0, std 1,1,1 (from the model)' && \
   $<TARGET_FILE:synet> convert color_features.onnx -o pre.synet --preprocess mean=0.5,0.25,0.125 --preprocess channels=BGR && \
   $<TARGET_FILE:synet> inspect pre.synet | grep -q 'preprocess 64x48 stretch, BGR, x0.00392157, mean 0.5,0.25,0.125, std 1,1,1' && \
   sh ${EXPECT_FAIL} 'expected three numbers' $<TARGET_FILE:synet> convert color_features.onnx -o bad.synet --preprocess mean=1,2")
set_tests_properties(cli_convert_preprocess_block PROPERTIES FIXTURES_REQUIRED obstacle_run LABELS cli)

# The bundled demo model (models/train/): our runtime against PyTorch's score on one bundled
# input (cosine >= 0.99999), and on the bundled sample `synet eval` must print the metric set
# with the model clearly better than chance, and `synet run` must STOP once the walkers
# are in the corridor (tests/cli/demo_model_test.sh states the bars).
set(DEMO_DIR ${CMAKE_CURRENT_BINARY_DIR}/demo_model)
add_test(NAME cli_demo_model_reference COMMAND sh -c
  "mkdir -p ${DEMO_DIR} && $<TARGET_FILE:synet> infer ${BUNDLED}/synet_demo.onnx --input image=${BUNDLED}/synet_demo_input.npy --output ${DEMO_DIR}/infer --threads 2 && \
   $<TARGET_FILE:npy_compare> ${DEMO_DIR}/infer/score.npy ${BUNDLED}/synet_demo_output.npy 0.99999")
add_test(NAME cli_demo_model_sample COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/demo_model_test.sh $<TARGET_FILE:synet>
  ${BUNDLED}/synet_demo.onnx ${BUNDLED}/synet_demo.yaml ${BUNDLED}/sample ${BUNDLED}/calib ${DEMO_DIR}/sample 0.80 0.95)
# calibrate --masks / --max-maxf-drop: the MaxF rule holds and its MaxF is synet eval's.
add_test(NAME cli_calibrate_max_maxf_drop COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_maxf_test.sh
  $<TARGET_FILE:synet> ${BUNDLED}/synet_demo.onnx ${BUNDLED}/sample ${DEMO_DIR}/maxf)
set_tests_properties(cli_demo_model_reference cli_demo_model_sample cli_calibrate_max_maxf_drop PROPERTIES LABELS "cli;model")

# synet calibrate: the known-answer colour model (one conv) must come out of
# INT8 with cosine >= 0.9999 against FP32; the bundled LORT model runs
# end to end (13 convs, quantize/dequantize at the island edges) and its INT8
# deploy file runs; an unreadable image is skipped, an empty set refused.
add_test(NAME cli_calibrate_int8 COMMAND sh -c
  "cd ${OBST_DIR} && $<TARGET_FILE:synet> calibrate color_features.onnx --images frames -o color_int8.synet > cal.txt && cat cal.txt && \
   grep -q '1 of 1 convolutions in INT8' cal.txt && \
   awk '/INT8 vs FP32/ { for (i = 1; i <= NF; ++i) if ($i == \"cosine\") c = $(i + 1) } END { exit !(c >= 0.9999) }' cal.txt && \
   $<TARGET_FILE:synet> inspect color_int8.synet | grep -q QConv && \
   $<TARGET_FILE:synet> calibrate ${BUNDLED}/lort_tiny.onnx --images frames --method entropy -o tiny_int8.synet > tiny.txt && cat tiny.txt && \
   grep -q '13 of 13 convolutions in INT8' tiny.txt && grep -q '4 PSP branch convolution(s) (ResizeConv) with an INT8 GEMM' tiny.txt && \
   $<TARGET_FILE:synet> bench tiny_int8.synet --runs 3 > /dev/null && $<TARGET_FILE:synet_alloc_count_test> tiny_int8.synet && \
   $<TARGET_FILE:synet> calibrate ${BUNDLED}/lort_tiny.onnx --images frames --target-cosine 0.99995 --trt-cache tiny.cache \
     -o tiny_mixed.synet > mixed.txt && cat mixed.txt tiny.cache && head -1 tiny.cache | grep -q '^TRT-' && \
   grep -Eq '^image: [0-9a-f]{8}$' tiny.cache && grep -Eq '^/psp/Concat[^:]*: [0-9a-f]{8}$' tiny.cache && \
   ! grep -q resize_conv tiny.cache && \
   awk '/INT8 vs FP32/ { for (i = 1; i <= NF; ++i) if ($i == \"cosine\") c = $(i + 1) } END { exit !(c >= 0.99995) }' mixed.txt && \
   mkdir -p bad && cp frames/f0001.ppm bad/ && echo junk > bad/broken.png && \
   $<TARGET_FILE:synet> calibrate color_features.onnx --images bad -o bad.synet 2> bad.err > /dev/null && grep -q 'skipping .*broken.png' bad.err && \
   mkdir -p empty && sh ${EXPECT_FAIL} 'no usable image' $<TARGET_FILE:synet> calibrate color_features.onnx --images empty -o e.synet")
set_tests_properties(cli_calibrate_int8 PROPERTIES FIXTURES_REQUIRED obstacle_run LABELS cli)
# synet calibrate on linear layers: a tiny ViT-like model (2 encoder blocks, 8
# MatMul + Add linear layers, a Gemm head, fused Attention; made by torch at
# test time) must get all 9 linear layers into QLinear with held-out cosine
# >= 0.999 vs FP32 (measured 0.99993); --keep-fp32 works on a Gemm; mixed
# precision over linear layers reaches its target; the INT8 file runs without
# a heap allocation per run (QLinear packs its weights at load); with
# --int8-attention both attention ops get INT8 scores, the cosine stays >= 0.999
# and the file still allocates nothing per run.
add_test(NAME cli_calibrate_int8_linear COMMAND sh -c
  "cd ${OBST_DIR} && ${SYNET_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_tiny_transformer.py tiny_vit.onnx && \
   $<TARGET_FILE:synet> calibrate tiny_vit.onnx --images frames -o tiny_vit_int8.synet > vit.txt && cat vit.txt && \
   grep -q 'and 9 of 9 linear layers (MatMul / Gemm) in INT8' vit.txt && \
   awk '/INT8 vs FP32/ { for (i = 1; i <= NF; ++i) if ($i == \"cosine\") c = $(i + 1) } END { exit !(c >= 0.999) }' vit.txt && \
   $<TARGET_FILE:synet> inspect tiny_vit_int8.synet | grep -Eq 'QLinear +9 nodes' && \
   $<TARGET_FILE:synet> bench tiny_vit_int8.synet --runs 3 > /dev/null && \
   $<TARGET_FILE:synet_alloc_count_test> tiny_vit_int8.synet && \
   $<TARGET_FILE:synet> calibrate tiny_vit.onnx --images frames --keep-fp32 /head/Gemm -o vit_keep.synet > keep.txt && \
   grep -q 'and 8 of 9 linear layers' keep.txt && grep -q 'FP32: /head/Gemm: kept in FP32 by request' keep.txt && \
   $<TARGET_FILE:synet> calibrate tiny_vit.onnx --images frames --target-cosine 0.99998 -o vit_mixed.synet > vmixed.txt && \
   cat vmixed.txt && grep -q 'sensitive (mixed precision)' vmixed.txt && \
   awk '/INT8 vs FP32/ { for (i = 1; i <= NF; ++i) if ($i == \"cosine\") c = $(i + 1) } END { exit !(c >= 0.99998) }' vmixed.txt && \
   $<TARGET_FILE:synet> calibrate tiny_vit.onnx --images frames --int8-attention -o vit_attn.synet > vattn.txt && \
   cat vattn.txt && grep -q 'and 2 of 2 attention ops with INT8 scores' vattn.txt && \
   awk '/INT8 vs FP32/ { for (i = 1; i <= NF; ++i) if ($i == \"cosine\") c = $(i + 1) } END { exit !(c >= 0.999) }' vattn.txt && \
   $<TARGET_FILE:synet> inspect vit_attn.synet > vattn_graph.txt && grep -Eq 'Attention +2 nodes' vattn_graph.txt && \
   $<TARGET_FILE:synet_alloc_count_test> vit_attn.synet")
set_tests_properties(cli_calibrate_int8_linear PROPERTIES FIXTURES_REQUIRED obstacle_run LABELS cli)

# synet calibrate and run on a tiny CNN with a 7x7 stride-2 stem, a MaxPool, a
# constant-A MatMul and a ReduceL2 over channels (made by torch at test time):
# the MaxPool stays inside the INT8 island (no QuantizeLinear after it), held-out
# cosine >= 0.999, and neither the INT8 nor the FP32 file allocates per run.
add_test(NAME cli_calibrate_int8_stem COMMAND sh -c
  "cd ${OBST_DIR} && ${SYNET_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_tiny_stem_cnn.py tiny_stem.onnx && \
   $<TARGET_FILE:synet> calibrate tiny_stem.onnx --images frames -o tiny_stem_int8.synet > stem.txt && cat stem.txt && \
   grep -q '3 of 3 convolutions in INT8' stem.txt && \
   awk '/INT8 vs FP32/ { for (i = 1; i <= NF; ++i) if ($i == \"cosine\") c = $(i + 1) } END { exit !(c >= 0.999) }' stem.txt && \
   test \"$($<TARGET_FILE:synet> inspect tiny_stem_int8.synet | awk '/^ +[0-9]+ / { printf \"%s \", $2 }')\" = \
        'QuantizeLinear QConv MaxPool QConv QConv MatMul ReduceL2 ' && \
   $<TARGET_FILE:synet_alloc_count_test> tiny_stem_int8.synet && \
   $<TARGET_FILE:synet> convert tiny_stem.onnx -o tiny_stem.synet && $<TARGET_FILE:synet_alloc_count_test> tiny_stem.synet")
set_tests_properties(cli_calibrate_int8_stem PROPERTIES FIXTURES_REQUIRED obstacle_run LABELS cli)

# synet calibrate --qdq-onnx: the bundled demo model's calibration exported as QDQ ONNX must pass
# onnx.checker, ONNX Runtime must fuse its Convs into QLinearConv and agree with our INT8 deploy
# file, and a 10% error in one Conv's weight scales must be caught (qdq_onnx_test.py states the
# tolerance). Skips (77) without onnxruntime-node, except under SYNET_REQUIRE_ACCEPTANCE=1.
add_test(NAME cli_calibrate_qdq_onnx COMMAND ${SYNET_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/qdq_onnx_test.py
  $<TARGET_FILE:synet> ${BUNDLED}/synet_demo.onnx ${BUNDLED}/calib ${BUNDLED}/synet_demo_input.npy
  ${CMAKE_CURRENT_BINARY_DIR}/qdq_onnx ${PROJECT_SOURCE_DIR}/bench/ort)
set_tests_properties(cli_calibrate_qdq_onnx PROPERTIES LABELS cli SKIP_RETURN_CODE 77)
# The same on the tiny ViT of cli_calibrate_int8_linear (8 MatMul + bias Add, a Gemm head): its
# 9 linear layers exported with our int8 weights, ORT must fuse all 9 (QGemm), agree within the
# tighter tolerance qdq_onnx_test.py states, and miss it with one linear layer's scales 10% off.
add_test(NAME cli_calibrate_qdq_onnx_linear COMMAND ${SYNET_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/qdq_onnx_test.py
  $<TARGET_FILE:synet> ${CMAKE_CURRENT_BINARY_DIR}/qdq_onnx_linear/tiny_vit.onnx ${OBST_DIR}/frames
  ${OBST_DIR}/frames/f0040.ppm ${CMAKE_CURRENT_BINARY_DIR}/qdq_onnx_linear ${PROJECT_SOURCE_DIR}/bench/ort
  --make-model ${CMAKE_CURRENT_SOURCE_DIR}/make_tiny_transformer.py --tolerance 0.9998,2)
set_tests_properties(cli_calibrate_qdq_onnx_linear PROPERTIES FIXTURES_REQUIRED obstacle_run LABELS cli
  SKIP_RETURN_CODE 77)
add_test(NAME cli_calibrate_qdq_needs_onnx COMMAND ${EXPECT_FAIL} "qdq-onnx needs the .onnx model"
  $<TARGET_FILE:synet> calibrate ${CMAKE_BINARY_DIR}/lort_tiny.synet --images ${BUNDLED}/calib -o ${CMAKE_BINARY_DIR}/q.synet
  --qdq-onnx ${CMAKE_BINARY_DIR}/q.onnx)
set_tests_properties(cli_calibrate_qdq_needs_onnx PROPERTIES FIXTURES_REQUIRED bundled_synet LABELS cli)
