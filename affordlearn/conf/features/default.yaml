# extract-features: the paper's named vector (docs/ARCHITECTURE.md, features).
fpfh:
  names: [fpfh_r5cm, fpfh_r2cm, fpfh_r6cm]  # the FPFH groups' names ...
  radii_m: [0.05, 0.02, 0.06]  # ... and their support radii
  words: [40, 20, 40]        # k-means codebook sizes (= histogram widths)
  voxel_fraction: 0.2        # each radius on its own voxel grid of radius * this
  max_voxels: 3000           # larger grids are coarsened (caps the cost of big, close objects)
hog:
  words: 40                  # k-means codebook size of the HoG words (= histogram width)
  patch_px: 96               # square object patch the HoG blocks tile
primitives:
  voxel_m: 0.004             # fits run on this grid (normals from 2 voxels around)
  tolerance_m: 0.005         # inlier distance to the surface
  max_angle_deg: 30.0        # inlier normal deviation
  iterations: 256            # hypotheses per primitive (the cuboid uses a quarter)
  max_points: 1000           # seeded subsample of grid points
codebook:
  max_descriptors: 20000     # pooled descriptors are subsampled (seeded) to this for k-means
fit_sample: 500              # codebooks are fitted on a seeded sample of this many captures (null: all)
batch: 64                    # captures scored together (material classifier, CNN); extract's shards are cut at multiples
crop_pad: 0.1                # image crop margin (material classifier, CNN, HoG patch)
min_points: 10               # objects with fewer points are skipped
material:
  folder: null               # material image folder (class = subfolder); null = the latest synth artifact's materials/
  classifier:                # MaterialClassifier settings (affordlearn/features/material.py)
    n_pca: 64                # PCA dimension of dense RootSIFT
    n_gmm: 32                # GMM components of the Fisher vector
    svm_c: 1.0               # C of its linear SVM
    max_descriptors: 50000   # SIFT descriptors subsampled (seeded) to fit PCA and the GMM
cnn:
  model: models/mobilenetv2-12-int8.onnx   # without the file: no cnn.npz, material classifier on the Fisher vector alone
reuse_models_from: null      # a features artifact key: load its codebooks and material model instead of fitting
