add_library(pernav_learn STATIC
  src/nn.cpp
  src/nn_dense.cpp
  src/nn_conv.cpp
  src/nn_lstm.cpp
  src/nn_losses.cpp
  src/nn_adam.cpp
  src/checkpoint.cpp
  src/buffers.cpp
  src/td3.cpp
  src/vae.cpp
  src/predictor.cpp
  src/profile.cpp
  src/kernels/kernels.cpp
  src/kernels/gemm_avx2.cpp
  src/kernels/gemm_avx512.cpp)
target_include_directories(pernav_learn PUBLIC include)
# The AVX-512 build of the fixed-order kernels (learn/kernels.h): this file
# only, chosen at run time; every other file keeps the x86-64-v3 baseline.
set_source_files_properties(src/kernels/gemm_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512vl;-mavx512bw;-mavx512dq")
# Eigen must stay single-threaded: results may not depend on the thread count.
target_compile_definitions(pernav_learn PUBLIC EIGEN_DONT_PARALLELIZE)
target_link_libraries(pernav_learn PUBLIC Eigen3::Eigen pernav::common)
add_library(pernav::learn ALIAS pernav_learn)
