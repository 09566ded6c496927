add_executable(umbra main.cpp render_command.cpp info_command.cpp progress.cpp)
target_link_libraries(umbra PRIVATE umbra_core CLI11::CLI11)
