"""The object library: every category builds, with realistic sizes, and compiles as MJCF."""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from ovnav.scenes.labels import label_model
from ovnav.scenes.mjcf import MeshAssets, object_body, to_bytes
from ovnav.scenes.objects import FLAT, build, constructible_categories
from ovnav.scenes.vocabulary import VOCABULARY, by_key


def test_at_least_40_categories_constructible():
    assert len(constructible_categories()) >= 40
    assert len(constructible_categories()) == len(VOCABULARY)


def test_variants_sizes_and_colours():
    for category in constructible_categories():
        models = [build(category, np.random.default_rng(seed)) for seed in range(12)]
        sizes = np.array([m.size_m for m in models])
        assert sizes.max(axis=1).min() >= 0.25, category.name  # big enough for a camera at 1.31 m
        assert sizes[:, 2].max() <= 2.1, category.name
        assert len({tuple(np.round(s, 3)) for s in sizes}) > 1, category.name
        colours = {tuple(np.round(p.rgba, 3)) for m in models for p in m.parts}
        assert len(colours) > 1, category.name
        assert all(m.bounds[0][2] >= -1e-9 for m in models), category.name
        if category.key != "rug":
            assert all(m.placement != FLAT for m in models)


def test_typical_sizes():
    chair = build(by_key("chair"), np.random.default_rng(0)).size_m
    assert 0.4 <= chair[0] <= 0.55 and 0.8 <= chair[2] <= 1.0
    sofa = build(by_key("sofa"), np.random.default_rng(0)).size_m
    assert 1.5 <= sofa[0] <= 2.3 and 0.75 <= sofa[2] <= 0.95


def test_every_category_compiles_and_is_labelled():
    root = ET.Element("mujoco")
    world = ET.SubElement(root, "worldbody")
    assets = MeshAssets()
    for index, category in enumerate(constructible_categories()):
        object_body(world, build(category, np.random.default_rng(index)), 0, (3.0 * index, 0, 0), 0.0, assets)
    assets.write_assets(ET.SubElement(root, "asset"))
    model = mujoco.MjModel.from_xml_string(to_bytes(root).decode(), assets=assets.files())
    labels = label_model(model)
    assert sorted(i.category.key for i in labels.instances) == sorted(c.key for c in constructible_categories())
