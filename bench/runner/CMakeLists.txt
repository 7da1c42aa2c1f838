add_executable(env_bench env_bench.cpp)
target_link_libraries(env_bench PRIVATE pernav::runner_core)
target_compile_definitions(env_bench PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(datactl_bench datactl_bench.cpp)
target_link_libraries(datactl_bench PRIVATE pernav::runner_core)
target_compile_definitions(datactl_bench PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(latent_probe latent_probe.cpp)
target_link_libraries(latent_probe PRIVATE pernav::runner_core)

add_executable(critic_probe critic_probe.cpp)
target_link_libraries(critic_probe PRIVATE pernav::runner_core)

add_executable(bc_probe bc_probe.cpp)
target_link_libraries(bc_probe PRIVATE pernav::runner_core)
