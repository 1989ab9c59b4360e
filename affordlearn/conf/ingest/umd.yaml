# @package _global_
# UMD part affordance data set (Myers, Teo, Fermuller and Aloimonos, ICRA 2015): 105 tools of 17
# categories on a turntable, ~28 800 Kinect v1 frames with per-pixel part labels.
#   affordlearn extract ingest=umd captures=/data/part-affordance-dataset/tools
# <category>/<category>_NN/<category>_NN_XXXXXXXX_{rgb.jpg,depth.png,label.mat}; depth in mm.
# The object is <category>_NN; its labels are the parts present in its frames (label.mat
# gt_label), mapped to affordances by part_affordance below (docs/AFFORDANCES.md);
# ingest.category_table=umd with ingest.labels=category labels by category instead.
defaults:
  - default
  - _self_
ingest:
  rgb_pattern: '^(?P<category>[^/]+)/(?P<object>[^/]+)/(?P<capture>[^/]+)_rgb\.(jpg|png)$'
  depth_pattern: '^(?P<category>[^/]+)/(?P<object>[^/]+)/(?P<capture>[^/]+)_depth\.png$'
  mask_pattern: '^(?P<category>[^/]+)/(?P<object>[^/]+)/(?P<capture>[^/]+)_label\.mat$'
  labels: parts
  parts: [grasp, cut, scoop, contain, pound, support, wrap_grasp]   # gt_label 1..7
  part_affordance:
    grasp: handle_grasping   # an elongated handle meant to be held
    cut: cutting             # a blade
    scoop: null              # -> umd_scoop: no counterpart (a scoop's bowl neither contains nor is eaten from)
    contain: putting         # UMD's containers are open vessels (cups, bowls, pots): things are put in
    pound: pounding          # a hammer's or mallet's head
    support: null            # -> umd_support: a turner's or shovel's flat blade that carries things
    wrap_grasp: null         # -> umd_wrap_grasp: held by wrapping the hand round a body, not by a handle or loop
  extra_prefix: umd_
  intrinsics:                # UMD ships none: Kinect v1 defaults (ROS openni), override e.g. ingest.intrinsics.fx=...
    width: 640
    height: 480
    fx: 525.0
    fy: 525.0
    cx: 319.5
    cy: 239.5
    depth_scale: 1000.0      # depth PNG in millimetres
    depth_max_m: 2.0
