# segment-plane: table plane, the object above it, its cloud and mask (docs/ARCHITECTURE.md, segment; other sensors: docs/OWN_DATA.md).
# The rig (predict and transfer take these for new captures too; intrinsics and depth scale are
# ingest.intrinsics): the working depth range, the projector baseline, the colour-depth registration.
depth_min_m: 0.0             # readings nearer are missing (a wrist camera's own gripper)
depth_max_m: null            # readings beyond it are missing; null = intrinsics.json's depth_max_m
plane:
  distance_m: 0.01           # RANSAC inlier distance
  iterations: 200            # 3-point hypotheses (vectorised, seeded by `seed`)
  max_points: 6000           # hypotheses are scored on a seeded subsample
  min_facing_cos: 0.3        # the plane normal must face the camera (rejects walls seen edge-on)
  max_down: 0.4              # ... and up the image: its camera-y component at most this (a wall behind the table
                             # has +sin(tilt) for a camera tilted down; null: off, for a camera not upright)
table_surface: quadratic     # quadratic | plane: heights above a fitted cloth surface, or the plane
min_height_m: 0.01           # object seeds: points 1-50 cm above the table
max_height_m: 0.50           # ... and at most this high
grow_height_m: 0.004         # seeds grow into touching points at least this high (flat tools)
voxel_m: 0.01                # seed clustering grid (26-connected voxels)
min_cluster_points: 50       # smaller seed clusters are noise
fill_dropout: true           # missing-depth holes surrounded by table count as a flat object
min_hole_px: 150             # ... when at least this large (also the minimum colour-evidence blob)
hole_ring_px: 3              # width of the ring round a hole that must be table
hole_min_table_fraction: 0.75  # ... and the table surrounds it (else: a hole in the object, e.g. glass)
hole_min_radius_px: 6.0      # holes in the object this thick join its mask
shadow_baseline_m: 0.075     # projector-camera baseline (rig): missing runs it explains are shadow, not object (0: off)
colour_contrast: true        # pixels whose colour stands out from the table's count as a flat object
colour_sigma: 10.0           # ... beyond this many table standard deviations (Mahalanobis, CIELab)
table_erode_px: 10           # colour evidence only this far inside the table's edge
registration_px: 10          # ... and not within this of a tall object (the rig's colour-depth misregistration; 0: registered)
rest:                        # an object rests on the table and stands over it; other candidates are rejected (segments.csv `rejected`)
  quantile: 0.01             # its lowest points: this quantile of its heights above the table surface ...
  max_gap_m: 0.03            # ... at most this above it (times (z / 1 m)^2 beyond 1 m, as depth noise grows), or else
  min_feet_seen: 0.9         # ... the table under less than this share of its points in view: else held above it (a gripper)
  base_band_m: 0.02          # its base: its points within this of its lowest ...
  beyond_margin_m: 0.03      # ... where the table reaches at least this much farther from the camera, at the same bearing ...
  min_over_share: 0.5        # ... for at least this share of them: else, when at least
  min_wall_m: 0.5            # ... this wide, beyond the table's edge (a wall, a board, furniture; a narrower thing at
                             # the far edge is an object hiding the table behind itself)
min_relative_area: 0.25      # candidates left below this fraction of the largest are not chosen
mask_close_px: 5             # closing of the mask (fills depth pinholes)
outlier_voxel_m: 0.01        # object points with fewer than outlier_min_neighbours others in the 27 voxels
outlier_min_neighbours: 8    # ... of this edge around theirs are isolated (flying pixels at depth edges): dropped
outlier_gap_m: 0.02          # then clusters (voxels of this size) holding less than
outlier_min_cluster_share: 0.02  # ... this share of the object's points are dropped too
support:                     # the plane directly under the object, not the largest in view (a turntable, a box under a cloth)
  levels: 2                  # supports climbed (0: the largest plane alone)
  min_area_m2: 0.03          # a support's flat top covers at least this (convex hull) ...
  max_tilt_deg: 15.0         # ... lies within this of the table's orientation ...
  min_fraction: 0.3          # ... and holds this share of the segment's points
warn_box_long_m: 0.6         # the log names the captures whose segmented box is longer (a wall, not an object)
mask_source: auto            # auto: the data set's mask where index.csv has one, else the plane | plane | dataset
contact_sheet:               # contact_sheet.png: thumbnails per row and their width (px)
  columns: 10
  thumb_width: 192
