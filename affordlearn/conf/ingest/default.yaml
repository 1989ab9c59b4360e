# @package _global_
captures: null               # folder of captures (SPEC section 3); null = captures/ of the latest synth artifact
ingest:
  # Discovery: regexes over paths relative to the dataset root, with named groups
  # `object` (default: the folder name) and `capture` (the file stem before _rgb/_depth).
  rgb_pattern: '^(?P<object>[^/]+)/(?P<capture>[^/]+)_rgb\.(jpg|jpeg|png)$'
  depth_pattern: '^(?P<object>[^/]+)/(?P<capture>[^/]+)_depth\.png$'
  index_file: null           # optional CSV (capture, object, rgb, depth) listing captures instead of patterns
  affordance_columns: null   # null = every labels.csv column except object/category/material
  require_labels: true       # false: index unlabelled captures (used by predict)
