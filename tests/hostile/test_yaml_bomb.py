"""A 401-byte params file (nine levels of YAML anchors, ~387 million leaves)
hung the launcher for over 150 s (``run._depth_and_keys`` walked the aliased tree). Now the core
loader (reentry_gms.io.yaml_file) bounds alias uses and the expanded size on the composed node
graph before anything is constructed, for every YAML input: params files (each node, the
launcher), problem files, dispersion files, vehicle files."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from reentry_gms.cli import main
from reentry_gms.io import yaml_file
from reentry_gms.io.yaml_file import YamlFileError, read_yaml, yaml_shape
from tests.ros.harness import ROOT, NodeProcess

LEVELS = "abcdefghi"


def bomb(indent: str = "") -> str:
    """Nine anchors, each a list of nine aliases of the previous one: 9**9 leaves."""
    lines = [f"{indent}a: &a [1,1,1,1,1,1,1,1,1]"]
    for prev, name in zip(LEVELS, LEVELS[1:], strict=False):
        lines.append(f"{indent}{name}: &{name} [" + ",".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + "\n"


PARAMS_BOMB = "gms_analyzer:\n  ros__parameters:\n" + bomb("    ")


def _one_line(text: str, *words: str) -> str:
    lines = [s for s in text.strip().splitlines() if s.strip()]
    assert len(lines) == 1 and "Traceback" not in text, text
    for w in words:
        assert w in lines[0], text
    return lines[0]


def test_the_bomb_is_refused_from_the_node_graph_in_milliseconds(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(bomb())
    t0 = time.perf_counter()
    with pytest.raises(YamlFileError) as err:
        read_yaml(path)
    elapsed = time.perf_counter() - t0
    print(f"{len(bomb())}-byte bomb refused in {elapsed * 1e3:.1f} ms: {err.value}")
    assert elapsed < 5.0 and "aliases expanded" in str(err.value) and str(path) in str(err.value)


def test_expanded_shape_equals_the_constructed_document(tmp_path):
    """The memoised count is the count of the tree PyYAML builds (aliases expanded)."""
    import yaml

    text = "base: &b {x: 1, y: [1, 2, &c [3, 4]]}\nuse: [*b, *b, *c]\nmerge: {<<: *b, z: 2}\n"
    doc = yaml.safe_load(text)

    def walk(node, d=1):
        if isinstance(node, dict):
            kids = [walk(v, d + 1) for v in node.values()] + [(d + 1, 1, 0)] * len(node)
            return (max(k[0] for k in kids), 1 + sum(k[1] for k in kids),
                    len(node) + sum(k[2] for k in kids))  # fmt: skip
        if isinstance(node, list):
            kids = [walk(v, d + 1) for v in node]
            return (max((k[0] for k in kids), default=d), 1 + sum(k[1] for k in kids),
                    sum(k[2] for k in kids))  # fmt: skip
        return (d, 1, 0)

    loader = yaml.SafeLoader(text.replace("merge: {<<: *b, z: 2}\n", ""))
    shape = yaml_shape(loader.get_single_node())
    loader.dispose()
    depth, nodes, keys = walk({k: v for k, v in doc.items() if k != "merge"})
    assert (shape.depth, shape.nodes, shape.keys, shape.aliases) == (depth, nodes, keys, 3)


def test_recursive_alias_and_too_many_aliases(tmp_path, monkeypatch):
    path = tmp_path / "loop.yaml"
    path.write_text("a: &a [1, *a]\n")
    with pytest.raises(YamlFileError, match="recursive alias"):
        read_yaml(path)
    monkeypatch.setattr(yaml_file, "MAX_YAML_ALIASES", 10)
    path.write_text("a: &a 1\nb: [" + ", ".join(["*a"] * 11) + "]\n")
    with pytest.raises(YamlFileError, match="more than 10 alias uses"):
        read_yaml(path)
    path.write_text("a: &a 1\nb: [" + ", ".join(["*a"] * 10) + "]\n")
    assert read_yaml(path)["b"] == [1] * 10


def test_core_entry_points_refuse_the_bomb_one_line_exit_2(tmp_path, capsys):
    """`trajectory generate` (problem file), `analyze --vehicle`, `dispersion --config`."""
    from reentry_gms.paths import default_trajectory

    path = tmp_path / "bomb.yaml"
    path.write_text(bomb())
    out = tmp_path / "o"
    calls = {
        "trajectory generate": ["trajectory", "generate", str(path), "--out", str(out / "t.csv")],
        "analyze --vehicle": [
            "analyze", str(default_trajectory()), "--vehicle", str(path), "--out", str(out / "a"),
        ],
        "dispersion --config": [
            "dispersion", str(default_trajectory()), "--config", str(path),
            "--draws", "2", "--out", str(out / "d"),
        ],
    }  # fmt: skip
    for label, argv in calls.items():
        t0 = time.perf_counter()
        code = main(argv)
        elapsed = time.perf_counter() - t0
        err = capsys.readouterr().err
        with capsys.disabled():
            print(f"\n{label}: exit {code} in {elapsed:.2f} s: {err.strip()}")
        assert code == 2, (label, err)
        _one_line(err, str(path), "aliases expanded")
        assert elapsed < 60.0, label  # a hang guard (the bomb took > 150 s)
    assert not out.exists()


def test_node_and_launcher_refuse_the_bomb_params_file(tmp_path, domain_id):
    from reentry_advisory.ros.run import ParamsFileError, check_params_file

    path = tmp_path / "params.yaml"
    path.write_text(PARAMS_BOMB)
    assert len(PARAMS_BOMB.encode()) < 600
    t0 = time.perf_counter()
    with pytest.raises(ParamsFileError, match="aliases expanded"):
        check_params_file(str(path))
    assert time.perf_counter() - t0 < 5.0  # a hang guard; the error names the bound
    node = NodeProcess("gms_analyzer", "--params-file", str(path), domain_id=domain_id)
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-m", "reentry_advisory.cli", "launch", "--params-file", str(path),
         "--out", str(tmp_path / "run"), "--domain-id", str(domain_id)],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    launch_s = time.monotonic() - t0
    try:
        assert node.wait(timeout=120) == 2, node.output
    finally:
        node.stop()
    _one_line(node.output, str(path), "aliases expanded")
    print(f"launcher: exit {r.returncode} in {launch_s:.1f} s: {r.stderr.strip()}")
    assert r.returncode == 2, r.stdout + r.stderr
    _one_line(r.stderr, str(path), "aliases expanded")
    assert launch_s < 30.0  # a process start; was > 150 s
