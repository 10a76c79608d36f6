# Acceptance models: ONNX exports of real networks with PyTorch reference outputs,
# run end to end through import + runtime. The exports need Debian's python3 with
# torch/torchvision/onnx and minutes of CPU, so they are NOT part of ALL:
#   ninja acceptance_models && ctest -L model
# The bundled tiny model (committed under models/bundled/) needs no export and
# its test always runs.
set(SYNET_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch, torchvision and onnx (for exports)")
set(SYNET_ACCEPTANCE_DIR ${CMAKE_BINARY_DIR}/acceptance)
set(SYNET_ACCEPTANCE_MODELS resnet50 lort_r50_psp lort_r18_psp vit_b16 lraspp_mbv3)
set(SYNET_ACCEPTANCE_OPSETS 13 17)

set(_export_dir ${CMAKE_SOURCE_DIR}/models/export)
set(_export_deps ${_export_dir}/export_acceptance.py ${_export_dir}/lort.py ${_export_dir}/common.py)
# One export at a time: each holds a full model (up to ~1.5 GB) in memory.
set_property(GLOBAL APPEND PROPERTY JOB_POOLS synet_export=1)

set(_acceptance_outputs)
foreach(model IN LISTS SYNET_ACCEPTANCE_MODELS)
  set(_ref ${SYNET_ACCEPTANCE_DIR}/${model}_input.npy ${SYNET_ACCEPTANCE_DIR}/${model}_output.npy)
  set(_first TRUE)
  foreach(opset IN LISTS SYNET_ACCEPTANCE_OPSETS)
    set(_onnx ${SYNET_ACCEPTANCE_DIR}/${model}_opset${opset}.onnx)
    # The reference output does not depend on the opset: the first export makes
    # it, later ones depend on it and find it cached.
    if(_first)
      set(_outs ${_onnx} ${_ref})
      set(_deps ${_export_deps})
    else()
      set(_outs ${_onnx})
      set(_deps ${_export_deps} ${_ref})
    endif()
    add_custom_command(
      OUTPUT ${_outs}
      COMMAND ${SYNET_PYTHON} ${_export_dir}/export_acceptance.py
              --model ${model} --opset ${opset} --out ${SYNET_ACCEPTANCE_DIR}
      DEPENDS ${_deps}
      JOB_POOL synet_export
      COMMENT "Exporting acceptance model ${model} (opset ${opset})"
      VERBATIM)
    list(APPEND _acceptance_outputs ${_outs})
    set(_first FALSE)
  endforeach()
endforeach()
add_custom_target(acceptance_models DEPENDS ${_acceptance_outputs})

add_executable(synet_model_tests ${CMAKE_CURRENT_SOURCE_DIR}/model_conformance_test.cpp)
target_link_libraries(synet_model_tests PRIVATE
  synet_runtime synet_internal synet_npy synet_onnx_import GTest::gtest_main)
string(REPLACE ";" "," _models_csv "${SYNET_ACCEPTANCE_MODELS}")
string(REPLACE ";" "," _opsets_csv "${SYNET_ACCEPTANCE_OPSETS}")
target_compile_definitions(synet_model_tests PRIVATE
  SYNET_ACCEPTANCE_DIR_DEFAULT="${SYNET_ACCEPTANCE_DIR}"
  SYNET_BUNDLED_DIR="${CMAKE_SOURCE_DIR}/models/bundled"
  SYNET_ACCEPTANCE_MODEL_LIST="${_models_csv}"
  SYNET_ACCEPTANCE_OPSET_LIST="${_opsets_csv}")
synet_set_warnings(synet_model_tests)
gtest_discover_tests(synet_model_tests TEST_FILTER "BundledModel.*" DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS "model;unit" TIMEOUT 120)
# Big models on reference kernels with 2 threads take minutes each.
gtest_discover_tests(synet_model_tests TEST_FILTER "Acceptance/*" DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS model TIMEOUT 3600)

# npy_test.cpp lives in the unit-test binary (tests/runtime/) but needs the npy
# library; tests/CMakeLists.txt does not link it, so it is added here.
# TODO(lead): move into tests/CMakeLists.txt's target_link_libraries.

# `synet calibrate` imports linear layers single-output, as QLinear is:
# vit_b16's QKV projections, which `synet convert` writes as split outputs
# (pass_split_linear_outputs), must all become QLinear (49 of 49).
if(TARGET synet)
  set(_cal_dir ${CMAKE_CURRENT_BINARY_DIR}/calibrate_vit)
  add_test(NAME model_calibrate_vit_b16_all_linear COMMAND sh -c
    "test -f ${SYNET_ACCEPTANCE_DIR}/vit_b16_opset17.onnx || exit 77; \
     mkdir -p ${_cal_dir}/frames && \
     cp ${CMAKE_SOURCE_DIR}/models/bundled/calib/vtest_0060.jpg ${CMAKE_SOURCE_DIR}/models/bundled/calib/vtest_0140.jpg \
        ${_cal_dir}/frames/ && \
     $<TARGET_FILE:synet> calibrate ${SYNET_ACCEPTANCE_DIR}/vit_b16_opset17.onnx --images ${_cal_dir}/frames \
        -o ${_cal_dir}/vit_int8.synet > ${_cal_dir}/cal.txt; rc=$?; cat ${_cal_dir}/cal.txt; \
     echo \"synet calibrate exited with $rc\"; test $rc -eq 0 && \
     grep -q 'and 49 of 49 linear layers' ${_cal_dir}/cal.txt")
  set_tests_properties(model_calibrate_vit_b16_all_linear PROPERTIES LABELS model SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
