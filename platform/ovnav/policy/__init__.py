"""The OVSegDT policy: encoders, network, cached inference, checkpoints.

Read in this order: ``config`` (sizes, presets) -> ``model`` (the network; uses ``mask_encoder``,
``transformer``, ``seg_head``) -> ``inference`` (per-environment step cache) -> ``checkpoint``
(safetensors + JSON) -> ``export`` (ONNX step graph). Inputs come from ``image_encoder`` (frozen
EfficientNet-Lite0 / SigLIP ViT, features cached per frame) and ``text_encoder`` (MiniLM / SigLIP
text, memoised per text); ``navigator`` turns a checkpoint into an observation -> action policy.
"""
