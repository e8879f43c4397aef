"""Data for training and evaluation: the benchmarks' readers (`datasets`), grasp labels (`grasp`),
the synthetic table-top generator (`synthetic`), and the batches, transforms and augmentations
the Language-Grasp model trains on."""
