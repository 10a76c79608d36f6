# Kernel microbenchmarks (Google Benchmark). Each prints GFLOP/s and % of the
# FMA peak that fma_peak.cpp measures on this machine at start-up.
find_package(benchmark REQUIRED)

add_library(synet_fma_peak STATIC bench_main.cpp)
target_include_directories(synet_fma_peak PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(synet_fma_peak PUBLIC synet_fma_loop synet_runtime synet_internal benchmark::benchmark)
synet_set_warnings(synet_fma_peak)

add_executable(synet_sgemm_bench sgemm_bench.cpp)
target_link_libraries(synet_sgemm_bench PRIVATE synet_runtime synet_internal synet_fma_peak benchmark::benchmark)
synet_set_warnings(synet_sgemm_bench)

add_executable(synet_conv_bench conv_bench.cpp)
target_link_libraries(synet_conv_bench PRIVATE synet_runtime synet_internal synet_fma_peak benchmark::benchmark)
synet_set_warnings(synet_conv_bench)

add_executable(synet_attention_bench attention_bench.cpp)
target_link_libraries(synet_attention_bench PRIVATE synet_runtime synet_internal synet_fma_peak benchmark::benchmark)
synet_set_warnings(synet_attention_bench)

# INT8 kernels; vnni_peak.cpp measures the vpdpbusd peak the % figures use.
add_executable(synet_qgemm_bench qgemm_bench.cpp vnni_peak.cpp)
target_link_libraries(synet_qgemm_bench PRIVATE synet_runtime synet_internal synet_fma_peak benchmark::benchmark)
synet_set_warnings(synet_qgemm_bench)
