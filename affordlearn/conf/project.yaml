# affordlearn project: per-point importance maps on the objects (the paper's Fig. 5).
defaults:
  - base
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

project:
  objects_per_affordance: 4   # positive objects rendered per affordance (one capture each, the one with most points)
  splat_radius: null          # pixels; null: from the spacing of the projected points
  brightness: 0.45            # of the dimmed colour image under the splats
  min_side_px: 360            # small objects are rendered larger (upsampled image, splats at that resolution)
  margin: 0.12                # crop padding around the object, relative to its larger extent
  formats: [png]              # formats of the per-affordance panel figures
  dpi: 120                   # resolution of the maps and the lift plot
  # Part-bound affordances and the object parts (synth's truth/ part labels) that afford them: project
  # reports each one's lift, the share of importance on those parts over their share of the points.
  part_bound:
    handle_grasping: [handle]
    cutting: [blade]
    loop_grasping: [loop, ring]
    hammering: [head, face]
    pounding: [head, face]
    stirring: [handle, shaft]
    lifting_top: [lid, cap]
    drinking: [rim]
    spraying: [nozzle]
  lift_confidence: 0.95       # the lift's interval: percentile bootstrap over objects
  lift_bootstrap: 2000        # bootstrap resamples (seeded from seed)
