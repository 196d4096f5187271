add_executable(coni main.cpp arguments.cpp model_check_command.cpp sim_config_command.cpp author_command.cpp check_command.cpp fly_command.cpp)
target_link_libraries(coni PRIVATE coni_sim coni_trajectories)
