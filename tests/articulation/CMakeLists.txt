toolframe_add_test(toolframe_articulation_test
  SOURCES stages_test.cpp flap_test.cpp
  DEPS toolframe::articulation toolframe::dataset toolframe::synth toolframe::tool)
