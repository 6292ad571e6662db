toolframe_add_test(toolframe_synth_test SOURCES synth_test.cpp motion_tip_test.cpp flap_depth_test.cpp
          demo_datasets_test.cpp
  DEPS toolframe::synth toolframe::dataset toolframe::camera opencv_imgcodecs)
