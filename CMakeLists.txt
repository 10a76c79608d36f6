cmake_minimum_required(VERSION 3.22)
project(synet_rt VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SYNET_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(SYNET_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SYNET_BUILD_TOOLS "Build the offline tools (ONNX import; needs libonnx/protobuf)" ON)
option(SYNET_BUILD_TESTS "Build the test suite" ON)
option(SYNET_FUZZ "Build libFuzzer targets (needs clang)" OFF)

include(cmake/Warnings.cmake)
include(cmake/Sanitizers.cmake)

find_package(Threads REQUIRED)

# ---- on-board core: runtime + reference kernels (no protobuf, no OpenCV) ----
file(GLOB_RECURSE SYNET_RUNTIME_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/runtime/src/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/ref/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/common/*.cpp)
list(FILTER SYNET_RUNTIME_SOURCES EXCLUDE REGEX ".*/deploy_writer\\.cpp$")
add_library(synet_runtime STATIC ${SYNET_RUNTIME_SOURCES})
target_include_directories(synet_runtime
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/runtime/src ${CMAKE_CURRENT_SOURCE_DIR}/kernels)
# Internal headers are visible to the project's own tools and tests.
add_library(synet_internal INTERFACE)
target_include_directories(synet_internal INTERFACE
  ${CMAKE_CURRENT_SOURCE_DIR}/runtime/src ${CMAKE_CURRENT_SOURCE_DIR}/kernels)
target_link_libraries(synet_runtime PUBLIC Threads::Threads)
synet_set_warnings(synet_runtime)

# ---- optimized kernel sets: one folder per ISA, each compiled with its own
# flags and nothing else; the CPU is checked at run time before any is called.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  file(GLOB SYNET_AVX2_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/avx2/*.cpp)
  file(GLOB SYNET_AVX512_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/avx512/*.cpp)
  set_source_files_properties(${SYNET_AVX2_SOURCES} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mf16c")
  set_source_files_properties(${SYNET_AVX512_SOURCES} PROPERTIES
    COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512vnni;-mavx2;-mfma;-mf16c")
  target_sources(synet_runtime PRIVATE ${SYNET_AVX2_SOURCES} ${SYNET_AVX512_SOURCES})
  # The vecops kernels promise results identical to the reference kernels,
  # which x86-64's baseline (no FMA) never contracts: keep a*b+c unfused there.
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/kernels/avx2/vecops_avx2.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/kernels/avx512/vecops_avx512.cpp APPEND PROPERTY COMPILE_OPTIONS -ffp-contract=off)
  # AVX-VNNI (VEX vpdpbusd) only in the INT8 kernel that is called when the CPU has it.
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/kernels/avx2/qgemm_avx_vnni.cpp APPEND PROPERTY COMPILE_OPTIONS -mavxvnni)
  target_compile_definitions(synet_runtime PUBLIC SYNET_HAVE_X86_KERNELS=1)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  file(GLOB SYNET_NEON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/neon/*.cpp)
  file(GLOB SYNET_NEONDOT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/neondot/*.cpp)
  set_source_files_properties(${SYNET_NEONDOT_SOURCES} PROPERTIES COMPILE_OPTIONS "-march=armv8.2-a+dotprod")
  target_sources(synet_runtime PRIVATE ${SYNET_NEON_SOURCES} ${SYNET_NEONDOT_SOURCES})
  target_compile_definitions(synet_runtime PUBLIC SYNET_HAVE_NEON_KERNELS=1)
endif()
# INT8 kernels (q*.cpp): the requantisation is defined as separate float
# multiplies and adds (ref/qgemm_ref.h); never contract them into FMAs, so
# every set and the reference round identically (aarch64 has FMA in its baseline).
file(GLOB SYNET_QKERNEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*/q*.cpp)
set_property(SOURCE ${SYNET_QKERNEL_SOURCES} APPEND PROPERTY COMPILE_OPTIONS -ffp-contract=off)

# ---- deploy-file writer (offline, dependency-free) ----
add_library(synet_deploy_writer STATIC runtime/src/deploy/deploy_writer.cpp)
target_link_libraries(synet_deploy_writer PUBLIC synet_runtime synet_internal)
synet_set_warnings(synet_deploy_writer)

# ---- NumPy .npy reading/writing for the CLI and tests (offline, no deps) ----
file(GLOB SYNET_NPY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/common/*.cpp)
add_library(synet_npy STATIC ${SYNET_NPY_SOURCES})
target_include_directories(synet_npy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/apps/common)
target_link_libraries(synet_npy PUBLIC synet_runtime)
synet_set_warnings(synet_npy)

# ---- evaluation metrics (offline; no dependencies) ----
add_library(synet_eval STATIC apps/eval/traversability_metrics.cpp)
target_include_directories(synet_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/apps/eval)
synet_set_warnings(synet_eval)

# ---- the register-only FMA loop: the kernel benches' peak, `synet bench --floor` (no deps) ----
add_library(synet_fma_loop STATIC bench/fma_peak.cpp bench/peak_loop.cpp)
target_include_directories(synet_fma_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/bench)
synet_set_warnings(synet_fma_loop)

# ---- firmware bridge: traversability grids and the STOP decision (Eigen) ----
add_subdirectory(firmware_bridge/grid)

if(SYNET_BUILD_TOOLS)
  # Debian's ONNXConfig needs protobuf found first.
  find_package(Protobuf REQUIRED)
  find_package(ONNX REQUIRED)
  file(GLOB SYNET_IMPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/onnx_import/*.cpp)
  add_library(synet_onnx_import STATIC ${SYNET_IMPORT_SOURCES})
  target_include_directories(synet_onnx_import PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/models/onnx_import)
  target_compile_definitions(synet_onnx_import PUBLIC ONNX_NAMESPACE=onnx ONNX_ML=1)
  target_link_libraries(synet_onnx_import PUBLIC synet_runtime synet_internal synet_deploy_writer onnx onnx_proto protobuf::libprotobuf)
  synet_set_warnings(synet_onnx_import)

  # Camera / video / image I/O and preprocessing for `synet run` (OpenCV is
  # for pixels only; the runtime and kernels never link it).
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio photo highgui)
  file(GLOB SYNET_VISION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/vision/*.cpp)
  add_library(synet_vision STATIC ${SYNET_VISION_SOURCES})
  target_include_directories(synet_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/apps/vision)
  target_include_directories(synet_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(synet_vision PUBLIC synet_runtime synet_npy synet_grid synet_can_bridge opencv_core opencv_imgproc
                        opencv_imgcodecs opencv_videoio opencv_photo opencv_highgui)
  synet_set_warnings(synet_vision)

  file(GLOB SYNET_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/synet/*.cpp)
  add_executable(synet ${SYNET_APP_SOURCES})
  target_link_libraries(synet PRIVATE synet_runtime synet_internal synet_onnx_import synet_npy synet_vision synet_eval
                        synet_quantizer synet_qdq_export synet_fma_loop)
  synet_set_warnings(synet)
  # OpenCV DNN is only a peer for `synet bench --compare`; the runtime never links it.
  option(SYNET_WITH_OPENCV "Link OpenCV DNN into the synet CLI for bench --compare" ON)
  if(SYNET_WITH_OPENCV)
    find_package(OpenCV QUIET COMPONENTS core dnn)
    if(OpenCV_FOUND)
      target_compile_definitions(synet PRIVATE SYNET_HAVE_OPENCV=1)
      target_include_directories(synet SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
      target_link_libraries(synet PRIVATE ${OpenCV_LIBS})
      message(STATUS "synet bench --compare: OpenCV ${OpenCV_VERSION} DNN enabled")
    else()
      message(STATUS "synet bench --compare: OpenCV not found; OpenCV DNN comparison disabled")
    endif()
  endif()
endif()

# ---- INT8 calibration (offline): activation ranges, metrics, the graph quantizer ----
add_subdirectory(calibration)

if(SYNET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# After tests/: its tests use GoogleTest's gtest_discover_tests, included there.
add_subdirectory(firmware_bridge)  # CAN protocol, C99 decoder, encoder/transports, controller sim

if(SYNET_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Kernel microbenchmarks need Google Benchmark; skip them where it is absent.
find_package(benchmark QUIET)
if(benchmark_FOUND AND NOT SYNET_FUZZ)
  add_subdirectory(bench)
endif()
