"""The robot config file: the shipped example parses, defaults fill gaps, mistakes name file and field."""

import json

import pytest

from ovnav.errors import UserError
from ovnav.hal.config import DEFAULT_CONFIG_PATH, load_config
from ovnav.hal.contract import backend_class
from ovnav.hal.real_robot import RealRobot


def test_shipped_config_and_its_documentation_agree():
    config = load_config()
    assert config.source == str(DEFAULT_CONFIG_PATH)
    assert config.mid360.host_point_port == 56301 and config.create3.cmd_rate_hz == 15.0
    doc = (DEFAULT_CONFIG_PATH.parent / "ROBOT_CONFIG.md").read_text(encoding="utf-8")
    for section in ("create3", "zedx", "mid360", "safety"):
        for field in getattr(config, section).__dataclass_fields__:
            assert f"`{field}`" in doc, f"[{section}].{field} is not documented"


def test_json_and_defaults(tmp_path):
    path = tmp_path / "robot.json"
    path.write_text(json.dumps({"create3": {"domain_id": 7, "namespace": "c3"}, "mid360": {"point_data_type": 2}}))
    config = load_config(path)
    assert (config.create3.domain_id, config.create3.namespace, config.mid360.point_data_type) == (7, "c3", 2)
    assert config.safety.watchdog_s == 0.5


@pytest.mark.parametrize("text,match", [
    ("[create3]\ndomain = 3\n", r"\[create3\]: unknown field 'domain'"),
    ("[lidar]\nx = 1\n", "unknown section"),
    ("[mid360]\nhost_point_port = \"56301\"\n", "expected a number"),
    ("[mid360]\npoint_data_type = 4\n", "point_data_type"),
    ("[create3]\ntransport = \"zenoh\"\n", "cyclonedds or rclpy"),
    ("[create3\n", "cannot parse"),
    ("[zedx]\ncrop_to = \"hm3d\"\n", "crop_to: 'hm3d'; use none or a camera profile: ovon, zedx"),
])
def test_mistakes_name_the_file_and_field(tmp_path, text, match):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    with pytest.raises(UserError, match=match) as err:
        load_config(path)
    assert str(path) in str(err.value)


def test_backends_by_name():
    assert backend_class("real") is RealRobot
    with pytest.raises(UserError, match="sim, real, replay"):
        backend_class("gazebo")
    features = RealRobot(load_config().with_overrides(zedx={"depth": True})).observation_features
    assert features["rgb"].shape == (503, 283, 3) and features["depth_m"].shape == (503, 283)  # crop_to ovon
    assert features["lidar_points"].shape == (-1, 4)
    whole = RealRobot(load_config().with_overrides(zedx={"crop_to": "none"})).observation_features
    assert whole["rgb"].shape == (600, 960, 3)
