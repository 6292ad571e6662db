toolframe_add_test(toolframe_cli_test
  SOURCES cli_test.cpp bad_input_test.cpp formats_cli_test.cpp stereo_tip_cli_test.cpp motion_tip_cli_test.cpp flap_cli_test.cpp tactile_cli_test.cpp
  DEPS toolframe::cli toolframe::formats toolframe::tool toolframe::tactile toolframe::control opencv_imgcodecs opencv_imgproc opencv_videoio nlohmann_json::nlohmann_json)

# End to end: the real binary on the embedded default dataset, and on a bad one (exit code 2).
add_test(NAME toolframe_e2e_default_dataset
  COMMAND toolframe dataset validate ${PROJECT_SOURCE_DIR}/datasets/default)
add_test(NAME toolframe_e2e_default_info
  COMMAND toolframe dataset info ${PROJECT_SOURCE_DIR}/datasets/default)
add_test(NAME toolframe_e2e_missing_dataset
  COMMAND toolframe dataset validate ${PROJECT_SOURCE_DIR}/datasets/no-such-dataset)
set_tests_properties(toolframe_e2e_missing_dataset PROPERTIES WILL_FAIL TRUE)
add_test(NAME toolframe_e2e_tool_samples
  COMMAND toolframe tool validate ${PROJECT_SOURCE_DIR}/datasets/third_party/contract-samples/tool-array.json)
add_test(NAME toolframe_e2e_pivot_sample
  COMMAND toolframe pivot --poses ${PROJECT_SOURCE_DIR}/datasets/samples/pivot/poses.csv --units mm
          --out ${CMAKE_CURRENT_BINARY_DIR}/e2e_pivot)
set_tests_properties(toolframe_e2e_pivot_sample PROPERTIES
  PASS_REGULAR_EXPRESSION "36/40 inliers" LABELS "e2e" TIMEOUT 60)
# synth -> validate, end to end through the binary (each scene, small).
foreach(scene "stereo-tip --count 3 --width 320 --height 240 --focal-px 300"
              "motion-tip --frames 6 --width 320 --height 240 --focal-px 275"
              "flap-depth --frames 4 --pcd")
  string(REGEX MATCH "^[a-z-]+" name "${scene}")
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/e2e_synth_${name})
  add_test(NAME toolframe_e2e_synth_${name}
    COMMAND sh -c "rm -rf '${dir}' && '$<TARGET_FILE:toolframe>' synth ${scene} --out '${dir}' && '$<TARGET_FILE:toolframe>' dataset validate '${dir}'")
  set_tests_properties(toolframe_e2e_synth_${name} PROPERTIES LABELS "e2e" TIMEOUT 120)
endforeach()
set_tests_properties(toolframe_e2e_default_dataset toolframe_e2e_default_info toolframe_e2e_missing_dataset
  toolframe_e2e_tool_samples PROPERTIES LABELS "e2e" TIMEOUT 60)
# The stereo-tip detector, its evaluation and the ROC sweep on the embedded demo dataset, end to
# end; then the tool it wrote validates and exports.
set(st_dir ${CMAKE_CURRENT_BINARY_DIR}/e2e_stereo_tip)
add_test(NAME toolframe_e2e_stereo_tip
  COMMAND sh -c "rm -rf '${st_dir}' && T='$<TARGET_FILE:toolframe>' && D='${PROJECT_SOURCE_DIR}/datasets/stereo-drill-demo' && \
$T stereo-tip --dataset $D --out '${st_dir}' --overlays --threads 2 && \
$T eval stereo-tip --dataset $D --detections '${st_dir}/detections.jsonl' --tool '${st_dir}/tool.json' --out '${st_dir}' && \
$T eval roc --dataset $D --detections '${st_dir}/detections.jsonl' --out '${st_dir}' && \
$T tool validate '${st_dir}/tool.json' && test -s '${st_dir}/overlays/0001.png' && test -s '${st_dir}/roc.csv' && \
$T export --tool '${st_dir}/tool.json' --grasp g0001 --format kuka --force")
set_tests_properties(toolframe_e2e_stereo_tip PROPERTIES LABELS "e2e" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "TOOL_DATA")
add_test(NAME toolframe_e2e_stereo_tip_bad_dataset
  COMMAND toolframe stereo-tip --dataset ${PROJECT_SOURCE_DIR}/datasets/no-such --out ${CMAKE_CURRENT_BINARY_DIR}/e2e_st_bad)
set_tests_properties(toolframe_e2e_stereo_tip_bad_dataset PROPERTIES LABELS "e2e" TIMEOUT 60
  PASS_REGULAR_EXPRESSION "error: .*no-such")
# The flap tracker, its evaluation, and the tool it wrote (a revolute joint) validating and
# exporting to URDF with its revolute joint, end to end on the embedded flap-demo.
set(flap_dir ${CMAKE_CURRENT_BINARY_DIR}/e2e_flap)
add_test(NAME toolframe_e2e_flap
  COMMAND sh -c "rm -rf '${flap_dir}' && T='$<TARGET_FILE:toolframe>' && D='${PROJECT_SOURCE_DIR}/datasets/flap-demo' && \
$T flap --dataset $D --out '${flap_dir}' --self-box=-0.05,-0.05,-0.2,0.05,0.05,0.095 --threads 2 && \
$T eval flap --dataset $D --records '${flap_dir}/flap.jsonl' --tool '${flap_dir}/tool.json' --out '${flap_dir}' && \
$T tool validate '${flap_dir}/tool.json' && $T export --tool '${flap_dir}/tool.json' --format urdf")
set_tests_properties(toolframe_e2e_flap PROPERTIES LABELS "e2e" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "type=\"revolute\"")

# sim reach: the closed loop in MuJoCo meets its criteria (reached within 5 mm, clearance >= 3 cm,
# inside the joint ranges: exit 0) and writes its report; a missing model is refused (exit 2).
add_test(NAME toolframe_e2e_sim_reach
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" sim reach --out \"$1\" && test -s \"$1/report.json\" && test -s \"$1/trace-dynamic-guarded.csv\" && ! \"$0\" sim reach --out \"$1-bad\" --robots \"$1-none\" 2>/dev/null && test ! -e \"$1-bad\""
          $<TARGET_FILE:toolframe> ${CMAKE_CURRENT_BINARY_DIR}/e2e_sim_reach)
set_tests_properties(toolframe_e2e_sim_reach PROPERTIES LABELS "e2e" TIMEOUT 120)

# sim drill: the true tool frame places the tip within 3 mm (median, exit 0), the nominal one far off.
add_test(NAME toolframe_e2e_sim_drill
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" sim drill --out \"$1\" --grasps 6 && test -s \"$1/grasps.csv\" && grep -q placement_error_median_m \"$1/report.json\""
          $<TARGET_FILE:toolframe> ${CMAKE_CURRENT_BINARY_DIR}/e2e_sim_drill)
set_tests_properties(toolframe_e2e_sim_drill PROPERTIES LABELS "e2e" TIMEOUT 120)

# sim visual-servo: with the visual re-estimate the tip converges in the image despite the tool
# file's 2 cm error (exit 0), and both runs' traces are written.
add_test(NAME toolframe_e2e_sim_visual_servo
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" sim visual-servo --out \"$1\" && test -s \"$1/trace-visual.csv\" && test -s \"$1/trace-feed-forward.csv\""
          $<TARGET_FILE:toolframe> ${CMAKE_CURRENT_BINARY_DIR}/e2e_sim_visual_servo)
set_tests_properties(toolframe_e2e_sim_visual_servo PROPERTIES LABELS "e2e" TIMEOUT 120)

# sim drill on the embedded stereo demo with stereo-tip's tool file: the estimate is placed within
# 3 mm (median, exit 0).
add_test(NAME toolframe_e2e_sim_drill_stereo_tip
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" stereo-tip --dataset \"$2\" --out \"$1/st\" >/dev/null && \"$0\" sim drill --out \"$1/sim\" --dataset \"$2\" --tools \"$1/st/tool.json\" && grep -q grasps_without_estimate \"$1/sim/report.json\""
          $<TARGET_FILE:toolframe> ${CMAKE_CURRENT_BINARY_DIR}/e2e_sim_drill_st ${PROJECT_SOURCE_DIR}/datasets/stereo-drill-demo)
set_tests_properties(toolframe_e2e_sim_drill_stereo_tip PROPERTIES LABELS "e2e" TIMEOUT 120)

# sim contact: one trial per object (seed 1, the default 25 s) converges on all three objects (a
# single trial's means are not the 20-trial figures of Table 1, so exit 0 or 1 both count), the
# traces are written, and a bad option is exit 2 with nothing written.
add_test(NAME toolframe_e2e_sim_contact
  COMMAND sh -c "rm -rf \"$1\"; \"$0\" sim contact --out \"$1\" --trials 1; rc=$?; test $rc -le 1 && test -s \"$1/trace-soft-ball.csv\" && test $(grep -c '_trials_without_convergence\": 0' \"$1/report.json\") -eq 3 && ! \"$0\" sim contact --out \"$1-bad\" --trials 0 2>/dev/null && test ! -e \"$1-bad\""
          $<TARGET_FILE:toolframe> ${CMAKE_CURRENT_BINARY_DIR}/e2e_sim_contact)
set_tests_properties(toolframe_e2e_sim_contact PROPERTIES LABELS "e2e" TIMEOUT 120)

# sim edge: one cable (seed 1, 10 s after the contact) is followed: exit 0 (imprint kept, within
# 3 mm of the cable, 80 % of the guided distance), the trace and the cable are written.
add_test(NAME toolframe_e2e_sim_edge
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" sim edge --out \"$1\" --trials 1 --duration-s 10 && test -s \"$1/trace.csv\" && test -s \"$1/cable.csv\""
          $<TARGET_FILE:toolframe> ${CMAKE_CURRENT_BINARY_DIR}/e2e_sim_edge)
set_tests_properties(toolframe_e2e_sim_edge PROPERTIES LABELS "e2e" TIMEOUT 120)

# The recording chain of paper 1 sec. 5: sim pencil records its exploration as a tactile dataset,
# `dataset validate` accepts it, `tactile learn` learns the map from it, and sim pencil drawing with
# that map file gives the very trace of the in-memory map (the map's JSON round trip is exact).
add_test(NAME toolframe_e2e_sim_pencil_record_learn_replay
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" sim pencil --out \"$1/mem\" --trials 1 --seed 5 --record \"$1/rec\" && \"$0\" dataset validate \"$1/rec\" && \"$0\" tactile learn --dataset \"$1/rec\" --out \"$1/map.json\" && \"$0\" sim pencil --out \"$1/file\" --trials 1 --seed 5 --map \"$1/map.json\" && cmp \"$1/mem/trace.csv\" \"$1/file/trace.csv\""
          $<TARGET_FILE:toolframe> ${CMAKE_CURRENT_BINARY_DIR}/e2e_sim_pencil_rec)
set_tests_properties(toolframe_e2e_sim_pencil_record_learn_replay PROPERTIES LABELS "e2e" TIMEOUT 120)

# sim flip: two flaps (seeds 1-2) are turned to 80 deg with the contact kept, near the pad's
# centre and the normal aligned (exit 0); without any rolling (the ablation) the contact runs off
# the pad before the goal (exit 1, no trial keeps it); a bad option is exit 2 with nothing written.
add_test(NAME toolframe_e2e_sim_flip
  COMMAND sh -c "rm -rf \"$1\" \"$1-none\" && \"$0\" sim flip --out \"$1\" --trials 2 && test -s \"$1/trace.csv\" && grep -q '\"passed_trials\": 2' \"$1/report.json\"; test $? -eq 0 || exit 1; \"$0\" sim flip --out \"$1-none\" --trials 1 --roll none; test $? -eq 1 && grep -q '\"contact_kept_trials\": 0' \"$1-none/report.json\" && ! \"$0\" sim flip --out \"$1-bad\" --goal-deg 0 2>/dev/null && test ! -e \"$1-bad\""
          $<TARGET_FILE:toolframe> ${CMAKE_CURRENT_BINARY_DIR}/e2e_sim_flip)
set_tests_properties(toolframe_e2e_sim_flip PROPERTIES LABELS "e2e" TIMEOUT 120)

# sim pencil: three placements and slopes (seed 1): the contact is kept and the force stays below
# the limit over the whole stroke (exit 0); the trace is written.
add_test(NAME toolframe_e2e_sim_pencil
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" sim pencil --out \"$1\" --trials 3 && test -s \"$1/trace.csv\" && grep -q contact_kept_trials \"$1/report.json\""
          $<TARGET_FILE:toolframe> ${CMAKE_CURRENT_BINARY_DIR}/e2e_sim_pencil)
set_tests_properties(toolframe_e2e_sim_pencil PROPERTIES LABELS "e2e" TIMEOUT 120)
