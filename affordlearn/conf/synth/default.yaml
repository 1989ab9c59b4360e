# @package synth
# The default synthetic dataset: ~100 procedural household objects on a table, 2-3 Kinect-v1
# views each. Per-affordance positive counts follow the paper's Table 1 (scaled to n_captures).
n_objects: 100               # procedural objects in the dataset
n_captures: 266              # 2-3 views per object
rgb_format: jpg              # jpg | png (colour images; depth is always 16-bit PNG)
jpeg_quality: 92             # JPEG quality of the colour images (rgb_format=jpg)
plan:                        # choosing objects so label counts match the targets (seeded)
  pool_per_type: 16          # candidate instances drawn per object type
  iterations: 20000          # local-search steps
  min_per_type: 1            # every object type keeps at least this many objects (needs n_objects >= it x the 42 types)
intrinsics:                  # Kinect v1 (colour and depth share them; depth is shifted, see view)
  width: 640                 # image width (px)
  height: 480                # image height (px)
  fx: 570.3                  # focal length x (px)
  fy: 570.3                  # focal length y (px)
  cx: 319.5                  # principal point x (px)
  cy: 239.5                  # principal point y (px)
  depth_scale: 1000.0        # depth PNG units per metre (millimetres)
  depth_max_m: 2.0           # readings beyond this are background for the pipeline
kinect:                      # sensor model (Nguyen, Izadi and Lovell 2012; structured light)
  baseline_m: 0.075          # IR projector to IR camera
  disparity_focal_px: 580.0  # focal length of the IR camera, for disparity
  subpixel: 8                # disparity steps of 1/8 pixel
  z_min_m: 0.4               # no reading nearer than this
  z_max_m: 4.0               # ... nor farther than this
  grazing_start_deg: 72.0    # dropout on grazing surfaces begins at this incidence ...
  grazing_full_deg: 86.0     # ... and is total here
  speckle_dropout: 0.0005    # isolated missing pixels anywhere (share)
  blob_scale_px: 9.0         # size of the dropout patches on glass and metal
view:                        # how captures vary
  distance_m: [0.5, 0.9]     # camera to object
  elevation_deg: [35.0, 65.0]  # camera elevation above the table
  roll_deg: 3.0              # camera roll, plus or minus
  target_jitter_m: 0.02      # the camera aims this far off the object's centre at most
  light_elevation_deg: [30.0, 80.0]  # elevation of the directional light
  light_intensity: [0.55, 0.95]  # its intensity
  ambient: [0.2, 0.42]       # ambient light
  misregistration_px: [4, 2] # depth image shifted against colour by (dx, dy) ...
  misregistration_jitter_px: 1   # ... plus or minus this per capture
  platform_probability: 0.0  # share of views with the object on a raised platform (a turntable) on the table
  platform_size_m: 0.4       # ... its square top's side
  platform_height_m: [0.05, 0.15]  # ... and its height
  cloth_probability: null    # share of views on a plain cloth, the rest on the other surfaces alike; null: all 5 alike
  exposure: [0.9, 1.15]      # colour camera gain (when mean_grey is null)
  mean_grey: null            # auto exposure: the gain that gives the frame a mean 8-bit grey in this range; null: `exposure`
  white_balance: 0.06        # each channel's gain within 1 -/+ this
colour:                      # each uniform per capture in [low, high] (domain randomisation); low = high fixes it
  blur_sigma: [0.8, 0.8]     # optics of the Kinect's colour camera (Gaussian sigma, px)
  noise: [0.016, 0.016]      # sensor noise (standard deviation, fraction of full scale)
materials:                   # material image folder for the material classifier
  crops_per_class: 40        # rendered crops per material class
  size_px: 96                # crop side (px)
  distance_m: [0.22, 0.4]    # camera to the material sample
  min_coverage: 0.6          # fraction of the crop that must show the material
  attempts: 6                # renders tried per crop to reach min_coverage
contact_sheet:               # contact_sheet.png: n captures, columns per row, tile width (px)
  n: 12
  columns: 3
  tile_width: 320
