add_executable(umbra main.cpp job_options.cpp render_command.cpp info_command.cpp diff_command.cpp progress.cpp farm_commands.cpp)
target_link_libraries(umbra PRIVATE umbra_core umbra_proto CLI11::CLI11)
