"""Text encoders: MiniLM from the shipped package (offline), SigLIP's clear errors and local loading."""

import json

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.policy.text_encoder import build_text_encoder


def test_minilm_offline_ranks_synonyms_above_unrelated(monkeypatch):
    encoder = build_text_encoder("minilm")
    vectors = encoder.encode(["sofa", "couch", "toilet"])
    assert encoder.name == "minilm"
    assert vectors.shape == (3, encoder.dim) == (3, 384)
    assert vectors.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(vectors, axis=1), 1.0, atol=1e-5)
    sofa, couch, toilet = vectors
    assert float(sofa @ couch) > float(sofa @ toilet)


def test_minilm_memoises_each_text_once():
    encoder = build_text_encoder("minilm")
    first = encoder.encode(["plant", "chair"])
    size = encoder.cache_size
    again = encoder.encode(["chair", "plant", "chair"])
    assert encoder.cache_size == size
    np.testing.assert_array_equal(again[0], first[1])
    np.testing.assert_array_equal(again[2], first[1])
    assert build_text_encoder("minilm") is encoder
    assert encoder.encode([]).shape == (0, encoder.dim)


def test_siglip_without_weights_names_the_files():
    with pytest.raises(UserError, match="tokenizer.json"):
        build_text_encoder("siglip")


def test_siglip_missing_files_listed(tmp_path):
    (tmp_path / "config.json").write_text("{}")
    with pytest.raises(UserError, match="model.safetensors, tokenizer.json"):
        build_text_encoder("siglip", tmp_path)


def test_unknown_encoder_lists_choices():
    with pytest.raises(UserError, match="minilm, siglip"):
        build_text_encoder("clip")


def test_siglip_loads_a_local_directory(tmp_path):
    """A tiny random SigLIP text tower saved in the Hugging Face layout loads and encodes."""
    from tokenizers import Tokenizer, models, pre_tokenizers
    from transformers import SiglipTextConfig, SiglipTextModel

    words = ["<pad>", "<unk>", "sofa", "couch", "toilet"]
    tokenizer = Tokenizer(models.WordLevel({w: i for i, w in enumerate(words)}, unk_token="<unk>"))
    tokenizer.pre_tokenizer = pre_tokenizers.Whitespace()
    tokenizer.save(str(tmp_path / "tokenizer.json"))
    config = SiglipTextConfig(vocab_size=len(words), hidden_size=32, intermediate_size=64, num_hidden_layers=1,
                              num_attention_heads=2, max_position_embeddings=64, pad_token_id=0)
    SiglipTextModel(config).save_pretrained(tmp_path)
    assert json.loads((tmp_path / "config.json").read_text())["hidden_size"] == 32
    encoder = build_text_encoder("siglip", tmp_path)
    vectors = encoder.encode(["sofa", "couch"])
    assert vectors.shape == (2, 32) and vectors.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(vectors, axis=1), 1.0, atol=1e-5)
    assert not np.allclose(vectors[0], vectors[1])
