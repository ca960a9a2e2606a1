"""Reading a user's YAML file safely: bounded size, nesting and alias expansion, UTF-8 text,
safe loading (never constructs objects), every failure one line naming the file (and the line
where YAML knows it).

Bounds are judged on the composed node graph, before any Python object is built: an alias is a
reference to an earlier node, so nine levels of anchors in 401 bytes stand for ~387 million
values. The graph's expanded size (every alias counted as often as it is used) is computed once
per distinct node (memoised), so the check itself costs the file's size, not the expansion's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reentry_gms.errors import InputError

MAX_YAML_BYTES = 4 << 20  # 4 MiB; the suite's own files are a few KiB
MAX_YAML_DEPTH = 32  # nesting of mappings and lists
MAX_YAML_NODES = 100_000  # scalars, mappings and lists in one file, aliases expanded
MAX_YAML_ALIASES = 1_000  # alias uses (*name) in one file


class YamlFileError(InputError):
    """A YAML file that cannot be read; ``problem`` is the reason without the path."""

    def __init__(self, path: Path | str, problem: str, line: int | None = None) -> None:
        where = f"{path}:{line}" if line is not None else str(path)
        super().__init__(f"{where}: {problem}")
        self.path, self.problem, self.line = Path(path), problem, line


@dataclass(frozen=True)
class YamlShape:
    """The expanded size of a composed YAML document (aliases counted at every use)."""

    depth: int  # deepest nesting of mappings and lists (a scalar document: 1)
    nodes: int  # scalars, mappings and lists
    keys: int  # mapping keys
    aliases: int  # alias uses (a node reached again after its first visit)


def yaml_shape(root, max_nodes: int = MAX_YAML_NODES) -> YamlShape:
    """The shape of a composed yaml node graph, without recursion and without expanding it.

    ``max_nodes`` only bounds the integers (a billion-fold expansion stops growing past it); a
    recursive alias (a node that contains itself) is a YamlFileError-worthy ValueError."""
    import yaml

    memo: dict[int, tuple[int, int, int]] = {}  # id(node) -> (depth, nodes, keys), expanded
    uses: dict[int, int] = {}
    open_: set[int] = set()
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if not done:
            uses[key] = uses.get(key, 0) + 1
            if key in memo:
                continue
            if key in open_:
                raise ValueError("a recursive alias (a node that contains itself)")
            open_.add(key)
            stack.append((node, True))
            stack += [(c, False) for c in _children(node, yaml)]
            continue
        children = [memo[id(c)] for c in _children(node, yaml)]
        n_keys = len(node.value) if isinstance(node, yaml.MappingNode) else 0
        memo[key] = (
            1 + max((c[0] for c in children), default=0),
            min(max_nodes + 1, 1 + sum(c[1] for c in children)),
            min(max_nodes + 1, n_keys + sum(c[2] for c in children)),
        )
        open_.discard(key)
    depth, nodes, keys = memo[id(root)]
    return YamlShape(depth, nodes, keys, sum(n - 1 for n in uses.values()))


def _children(node, yaml) -> list:
    if isinstance(node, yaml.MappingNode):
        return [x for pair in node.value for x in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def read_yaml(
    path: Path | str,
    max_bytes: int = MAX_YAML_BYTES,
    loader: type | None = None,
    max_nodes: int = MAX_YAML_NODES,
    max_keys: int | None = None,
) -> Any:
    """The document of a YAML file, or YamlFileError naming the file.

    ``loader``: a ``yaml.SafeLoader`` subclass (default SafeLoader). Refused before anything is
    constructed: more than ``max_bytes``, not UTF-8, invalid YAML, nesting deeper than
    MAX_YAML_DEPTH, more than MAX_YAML_ALIASES alias uses, a recursive alias, more than
    ``max_nodes`` values or ``max_keys`` mapping keys with every alias expanded."""
    import yaml

    path = Path(path)
    try:
        with path.open("rb") as f:
            raw = f.read(max_bytes + 1)
    except FileNotFoundError:
        raise YamlFileError(path, "no such file") from None
    except OSError as exc:
        raise YamlFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if len(raw) > max_bytes:
        raise YamlFileError(path, f"larger than {max_bytes} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise YamlFileError(path, "not UTF-8 text") from None
    reader = (loader or yaml.SafeLoader)(text)
    try:
        root = reader.get_single_node()
        if root is None:
            return None
        _check_shape(path, root, max_nodes, max_keys)
        return reader.construct_document(root)
    except RecursionError:
        raise YamlFileError(path, f"nested deeper than {MAX_YAML_DEPTH} levels") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        line = mark.line + 1 if mark is not None else None
        raise YamlFileError(path, f"not valid YAML ({problem})", line) from None
    finally:
        reader.dispose()


def _check_shape(path: Path, root, max_nodes: int, max_keys: int | None) -> None:
    try:
        shape = yaml_shape(root, max(max_nodes, max_keys or 0))
    except ValueError as exc:
        raise YamlFileError(path, str(exc)) from None
    if shape.depth > MAX_YAML_DEPTH:
        raise YamlFileError(path, f"nested deeper than {MAX_YAML_DEPTH} levels")
    if shape.aliases > MAX_YAML_ALIASES:
        raise YamlFileError(
            path, f"more than {MAX_YAML_ALIASES} alias uses (*name), {shape.aliases} found"
        )
    if shape.nodes > max_nodes:
        raise YamlFileError(
            path, f"more than {max_nodes} values with its aliases expanded (the limit)"
        )
    if max_keys is not None and shape.keys > max_keys:
        raise YamlFileError(
            path, f"more than {max_keys} keys with its aliases expanded (the limit)"
        )
