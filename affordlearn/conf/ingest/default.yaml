# @package _global_
captures: null               # folder of captures (layout: docs/OWN_DATA.md); null = captures/ of the latest synth artifact
ingest:
  layout: folder             # folder: files found by the patterns (or index_file) | bop: BOP scenes (see bop.yaml)
  # Discovery: regexes over paths relative to the dataset root, with named groups
  # `object` (default: the folder name), `capture` (the file stem before _rgb/_depth) and, optionally, `category`.
  rgb_pattern: '^(?P<object>[^/]+)/(?P<capture>[^/]+)_rgb\.(jpg|jpeg|png)$'
  depth_pattern: '^(?P<object>[^/]+)/(?P<capture>[^/]+)_depth\.png$'  # the depth image of each capture (16-bit PNG)
  mask_pattern: null         # a third regex: the object mask the data set gives per capture (PNG, or .mat gt_label)
  index_file: null           # optional CSV (capture, object, rgb, depth) listing captures instead of patterns
  intrinsics:                # keys of intrinsics.json to replace (null: the file's); all 8 set: the file is not needed
    width: null
    height: null
    fx: null
    fy: null
    cx: null
    cy: null
    depth_scale: null
    depth_max_m: null
  labels: file               # file: labels.csv | category: ingest.category_table by category | parts: mask label ids
  category_table: null       # CSV category -> affordances (a path, or a shipped name: ycb, umd)
  parts: []                  # labels=parts: part name of label id 1, 2, ...
  part_affordance: {}        # labels=parts: part -> affordance column (null: an extra column <extra_prefix><part>)
  extra_prefix: ''           # prefix of the extra columns of unmapped parts
  bop:                       # layout=bop
    split: test              # the BOP split folder read
    object_names: {}         # obj_id -> object name (= category-table row)
  affordance_columns: null   # null = every labels.csv column except object/category/material
  require_labels: true       # false: index unlabelled captures (used by predict)
