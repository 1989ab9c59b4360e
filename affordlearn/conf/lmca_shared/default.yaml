# LMCA-R shared (method lmca_shared of transfer and predict): LMCA-R cross-validated over 25 splits on the
# feature groups the synthetic captures share with the captures being scored, plus CNN components.
max_shift_auc: 0.8     # a group is shared when a synthetic-vs-new classifier on it alone (domain_shift.csv, no
                       # labels) has ROC AUC at most this on every fold layout (auc_max)
cnn_components: 16     # and the first this many principal components of the CNN embedding (CNN-SVM's input), the
                       # axes fitted on each split's synthetic training captures, as further columns; 0: none
group_by: object       # the 25 splits and CV folds keep every view of a synthetic object on one side (train's plan
                       # redrawn as with split.group_by=object, same seeds), so c and lambda are chosen on objects
                       # the folds did not train on, as the new ones are; null: train's own splits
shift_folds: 5         # object-grouped folds of the synthetic-vs-new diagnostic per feature group
shift_layouts: 8       # fold layouts it is measured on (the first deterministic, the rest seeded): auc is their
                       # mean, auc_max the highest
