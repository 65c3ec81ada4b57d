"""Perception: goal segmenters (gt, yoloe, embedded), calibration, segmentation metrics, augmentation.

- ``segmenter``: the contract (``build_segmenter(name)``, ``SegmentationResult``) and the backend table;
- ``metrics``: appendix H.2 per-frame outcomes, FPR / FNR / mean IoU, per-category accumulation;
- ``augmentation``: appendix H.1 random lighting (Table I) as an observation transform;
- ``calibration`` + ``calibrate_cli`` (``platform calibrate``): per-category confidence thresholds;
- ``predicted_masks``: the env wrapper that observes predicted masks and keeps GT masks in ``info``;
- ``dataset`` + ``train_embedded``: rendered views of procedural scenes and the embedded segmenter's training;
- ``bench_seg`` (``platform bench seg``): segmenter latency and its share of a navigation step.
"""
