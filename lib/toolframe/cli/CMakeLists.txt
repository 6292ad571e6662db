toolframe_add_library(cli
  SOURCES app.cpp command_util.cpp dataset_commands.cpp eval_command.cpp flap_command.cpp formats_commands.cpp motion_tip_command.cpp pivot_command.cpp sim_command.cpp stereo_tip_command.cpp synth_command.cpp tactile_command.cpp video_command.cpp
          tool_commands.cpp
  PUBLIC_DEPS toolframe::core toolframe::synth
  PRIVATE_DEPS toolframe::sim toolframe::tactile toolframe::control toolframe::articulation toolframe::dataset toolframe::formats toolframe::motion_tip toolframe::tip_estimation toolframe::pivot toolframe::render toolframe::stereo_tip toolframe::tool CLI11::CLI11 opencv_core opencv_imgcodecs opencv_videoio)
