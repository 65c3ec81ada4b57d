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
    assert doc["summary"]["outcomes"]["success"] == 2
    for episode in doc["episodes"]:
        assert 0 <= episode["goal_first_seen_step"] <= episode["steps"]
        assert episode["closest_distance_m"] <= episode["final_distance_m"]
    printed = capsys.readouterr().out
    assert "SR" in printed and "outcomes: success 2, stopped_outside_radius 0" in printed
    per_distance = doc["summary"]["per_distance"]
    assert sum(row["episodes"] for row in per_distance.values()) == 2
    assert all(row["sr"] == 1.0 for row in per_distance.values()) and "start to goal" in printed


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
    for workers in ("1", "1", "2"):  # --sample draws from the policy's distribution, seeded per episode
        out = tmp_path / f"sampled{len(sampled)}.json"
        assert main(["eval", "--policy", str(checkpoint), "--episodes", str(path), "--n", "3", "--max-steps", "8",
                     "--sample", "--workers", workers, "--json", str(out), "--pictures", "0", "--quiet"]) == 0
        sampled.append(json.loads(out.read_text()))
    assert sampled[0]["sample"] is True and sampled[0]["temperature"] == 1.0
    assert sampled[0]["episodes"] == sampled[1]["episodes"] == sampled[2]["episodes"]
    out = tmp_path / "tempered.json"
    assert main(["eval", "--policy", str(checkpoint), "--episodes", str(path), "--n", "1", "--max-steps", "3",
                 "--temperature", "0.5", "--json", str(out), "--pictures", "0", "--quiet"]) == 0
    assert json.loads(out.read_text())["temperature"] == 0.5
    assert main(["eval", "--policy", str(checkpoint), "--episodes", str(path), "--temperature", "-1", "--quiet"]) == 2
    from ovnav.nav.evaluate import load_policy

    assert load_policy(str(checkpoint), 0, temperature=0.5).temperature == 0.5
    assert load_policy(str(checkpoint), 0).temperature == 0.0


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


def test_eval_audit_counts_the_teachers_labels_against_the_actions(two_rooms_episodes, tmp_path, capsys):
    path, _ = two_rooms_episodes
    out = tmp_path / "expert.json"
    assert main(["eval", "--policy", "expert", "--audit-teacher", "expert", "--episodes", str(path), "--n", "2",
                 "--json", str(out), "--pictures", "0", "--quiet"]) == 0
    expert = json.loads(out.read_text())
    audit = expert["summary"]["teacher_audit"]
    assert audit["teacher"] == "expert"
    assert audit["steps"] == sum(e["steps"] for e in expert["episodes"])  # one label per action taken
    assert audit["agreement"] == 1.0  # the deterministic expert does what it labels
    matrix = audit["matrix"]
    assert all(matrix[i][j] == 0 for i in range(4) for j in range(4) if i != j)
    assert matrix[0][0] == 2  # each episode ends with the STOP its teacher asked for
    assert audit["policy_share"] == audit["teacher_share"]
    assert abs(audit["policy_turn_share"] - (matrix[2][2] + matrix[3][3]) / audit["steps"]) < 1e-12
    assert "agreement 1.000" in capsys.readouterr().out
    out = tmp_path / "random.json"
    assert main(["eval", "--policy", "random", "--audit-teacher", "expert-tolerant", "--episodes", str(path),
                 "--n", "1", "--max-steps", "20", "--json", str(out), "--pictures", "0", "--quiet"]) == 0
    doc = json.loads(out.read_text())
    record = doc["episodes"][0]
    assert sum(map(sum, record["action_audit"])) == record["steps"]
    assert doc["summary"]["teacher_audit"]["agreement"] < 1.0
    assert "action_audit" in expert["episodes"][0]
    assert main(["eval", "--policy", "random", "--episodes", str(path), "--n", "1", "--max-steps", "5",
                 "--json", str(out), "--pictures", "0", "--quiet"]) == 0
    unaudited = json.loads(out.read_text())
    assert "teacher_audit" not in unaudited["summary"] and "action_audit" not in unaudited["episodes"][0]
