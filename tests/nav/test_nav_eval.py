"""'platform eval': teachers and a checkpoint through the policy package's hook, JSON and pictures."""

import json

from ovnav.cli import main


def test_eval_shortest_path_json_and_pictures(two_rooms_episodes, tmp_path, capsys):
    path, _ = two_rooms_episodes
    out = tmp_path / "sp.json"
    assert main(["eval", "--policy", "shortest-path", "--episodes", str(path), "--n", "2", "--json", str(out),
                 "--pictures", "1", "--quiet"]) == 0
    doc = json.loads(out.read_text())
    assert doc["summary"]["sr"]["mean"] == 1.0 and doc["summary"]["spl"]["mean"] > 0.8
    assert len(doc["episodes"]) == 2 and set(doc["summary"]["per_category"]) <= {"vase", "fan"}
    assert len(doc["pictures"]) == 1 and (tmp_path / "sp_topdown").is_dir()
    assert "SR" in capsys.readouterr().out


def test_eval_random_over_seeds_and_a_checkpoint(two_rooms_episodes, tmp_path):
    from ovnav.policy.checkpoint import save_checkpoint
    from ovnav.policy.model import build_policy

    path, _ = two_rooms_episodes
    out = tmp_path / "random.json"
    assert main(["eval", "--policy", "random", "--episodes", str(path), "--n", "2", "--seeds", "2",
                 "--json", str(out), "--pictures", "0", "--quiet"]) == 0
    doc = json.loads(out.read_text())
    assert doc["summary"]["seeds"] == [0, 1] and len(doc["episodes"]) == 4
    checkpoint = save_checkpoint(tmp_path / "tiny", build_policy("tiny"), data="random init")
    out = tmp_path / "tiny.json"
    assert main(["eval", "--policy", str(checkpoint), "--episodes", str(path), "--n", "1", "--max-steps", "3",
                 "--json", str(out), "--pictures", "0", "--quiet"]) == 0
    record = json.loads(out.read_text())["episodes"][0]
    assert 1 <= record["steps"] <= 3
    sampled = []
    for run in range(2):  # --sample draws actions from the policy's distribution, seeded: repeatable
        out = tmp_path / f"sampled{run}.json"
        assert main(["eval", "--policy", str(checkpoint), "--episodes", str(path), "--n", "2", "--max-steps", "8",
                     "--sample", "--json", str(out), "--pictures", "0", "--quiet"]) == 0
        sampled.append(json.loads(out.read_text()))
    assert sampled[0]["sample"] is True and sampled[0]["episodes"] == sampled[1]["episodes"]
    from ovnav.nav.evaluate import load_policy

    assert load_policy(str(checkpoint), 0, sample=True).sample and not load_policy(str(checkpoint), 0).sample


def test_eval_in_two_workers_gives_the_single_process_records(two_rooms_episodes, tmp_path):
    """``--workers 2``: episodes keep their reset seeds, so the expert's records are the same, in order,
    with the pictures of the first episodes."""
    path, _ = two_rooms_episodes
    docs = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}.json"
        assert main(["eval", "--policy", "expert", "--episodes", str(path), "--n", "4", "--seeds", "2",
                     "--workers", str(workers), "--json", str(out), "--pictures", "2", "--quiet"]) == 0
        docs.append(json.loads(out.read_text()))
    one, two = docs
    assert len(one["episodes"]) == 8 and one["episodes"] == two["episodes"]
    out = tmp_path / "start.json"
    assert main(["eval", "--policy", "expert", "--episodes", str(path), "--start", "2", "--n", "3", "--json", str(out),
                 "--pictures", "0", "--quiet"]) == 0
    ids = {e["episode_id"] for e in json.loads(out.read_text())["episodes"]}
    assert ids == {e.episode_id for e in two_rooms_episodes[1][2:5]}
    assert main(["eval", "--policy", "expert", "--episodes", str(path), "--start", "6", "--quiet"]) == 2
    assert one["summary"] == two["summary"] and len(two["pictures"]) == 2
