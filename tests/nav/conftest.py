"""Shared fixtures of the navigation tests: a small two-room scene, its episodes, goal embeddings, the privileged
state at the start of its first episode."""

import pytest

from ovnav.nav import episodes as episode_io
from ovnav.nav.generate import GenerateConfig, generate

TWO_ROOMS_XML = """
<mujoco model="two_rooms">
  <visual><quality shadowsize="0" offsamples="0"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="4 3 0.1" rgba="0.6 0.5 0.4 1"/>
    <geom name="wall_n" type="box" size="3.1 0.05 1.2" pos="0 2.05 1.2" rgba="0.9 0.9 0.9 1"/>
    <geom name="wall_s" type="box" size="3.1 0.05 1.2" pos="0 -2.05 1.2" rgba="0.9 0.9 0.9 1"/>
    <geom name="wall_e" type="box" size="0.05 2.1 1.2" pos="3.05 0 1.2" rgba="0.9 0.9 0.9 1"/>
    <geom name="wall_w" type="box" size="0.05 2.1 1.2" pos="-3.05 0 1.2" rgba="0.9 0.9 0.9 1"/>
    <!-- the dividing wall at x = 0 with a 0.9 m doorway at y in [1.1, 2.0] -->
    <geom name="divider" type="box" size="0.05 1.55 1.2" pos="0 -0.45 1.2" rgba="0.9 0.9 0.9 1"/>
    <body name="obj:sofa:0" pos="-2.2 -1.4 0.4"><geom type="box" size="0.7 0.4 0.4" rgba="0.2 0.3 0.6 1"/></body>
    <body name="obj:chair:0" pos="-1.0 1.2 0.45"><geom type="box" size="0.22 0.22 0.45" rgba="0.5 0.3 0.2 1"/></body>
    <body name="obj:vase:0" pos="2.4 -1.5 0.5"><geom type="cylinder" size="0.15 0.5" rgba="0.8 0.2 0.2 1"/></body>
    <body name="obj:fan:0" pos="2.5 1.5 0.6"><geom type="box" size="0.2 0.2 0.6" rgba="0.3 0.3 0.3 1"/></body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="session")
def two_rooms(tmp_path_factory):
    """Path of the two-room test scene (west: sofa, chair; east: vase, fan; one doorway)."""
    path = tmp_path_factory.mktemp("scenes") / "two_rooms.xml"
    path.write_text(TWO_ROOMS_XML)
    return path


@pytest.fixture(scope="session")
def two_rooms_episodes(two_rooms, tmp_path_factory):
    """(path, episodes): 6 val_unseen episodes (goals: vase, fan in the east room) in the two-room scene."""
    episodes = generate([str(two_rooms)], GenerateConfig(split="val_unseen", n=6, seed=0, min_distance_m=2.5))
    path = episode_io.save(tmp_path_factory.mktemp("episodes") / "two_rooms.json.gz", episodes, "val_unseen")
    return path, episodes


@pytest.fixture(scope="session")
def embeddings(two_rooms_episodes):
    """The real MiniLM embeddings of the whole vocabulary (the encoder loads once per session)."""
    from ovnav.nav.env import embed_goal_texts

    return embed_goal_texts([e.goal_text for e in two_rooms_episodes[1]], "minilm")


@pytest.fixture
def start_state(two_rooms_episodes, embeddings):
    """The privileged state at the start of the first two-room episode (goal: the vase at (2.4, -1.5) in the east
    room; its env open meanwhile)."""
    from ovnav.nav.env import EnvConfig, ObjectNavEnv

    path, episodes = two_rooms_episodes
    env = ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(45, 80)), episodes=episodes[:1],
                       goal_embeddings=embeddings)
    try:
        env.reset(seed=0)
        yield env.privileged_state()
    finally:
        env.close()
