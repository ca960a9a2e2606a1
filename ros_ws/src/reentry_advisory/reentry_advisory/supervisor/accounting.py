"""The launcher's end-of-run accounting: per topic, what was published against what the analyzer
and the monitor received and what the bag and the .rrd hold, read back from the files.

Nothing here trusts a recorder's own counter for "written": the bag is read with the ``mcap``
library (its summary statistics, or record by record with CRC checks when the file was not
finished) and the .rrd with Rerun's own reader (``rerun.chunk.RrdReader``; the rerun_recorder marks
every message it logged under ``/recorder/<topic>``). Any shortfall is a :class:`Loss`.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

COLUMNS = ("published", "analyzer", "monitor", "bag", "rrd")
HEADINGS = {
    "published": "published",
    "analyzer": "analyzer rx",
    "monitor": "monitor rx",
    "bag": "bag",
    "rrd": ".rrd",
}
DIAGNOSTICS_ROW = "/diagnostics (player, analyzer, monitor)"
COCKPIT_ROW = "cockpit frames"
UNCOUNTED = "bag only: what its publishers sent is not counted (no loss check)"
ROSOUT_NOTE = "every node's log lines: what they sent is not counted (no loss check)"


@dataclass
class Row:
    """One topic; None = not applicable (that node does not take the topic, or no recorder)."""

    topic: str
    published: int | None = None
    analyzer: int | None = None
    monitor: int | None = None
    bag: int | None = None
    rrd: int | None = None
    expected: int | None = None  # what should have been published (e.g. one per flight state)
    note: str = ""

    def cell(self, column: str) -> int | None:
        return getattr(self, column)


@dataclass
class Loss:
    topic: str
    where: str  # a column name, or "published" against the expected count
    expected: int
    got: int

    def line(self) -> str:
        what = {
            "published": "published",
            "analyzer": "received by gms_analyzer",
            "monitor": "received by hq_monitor",
            "bag": "in the bag",
            "rrd": "in the .rrd",
        }[self.where]
        return (
            f"LOSS: {self.topic}: {self.expected} expected, {self.got} {what} "
            f"({self.expected - self.got} missing)"
        )


# Topics whose messages carry (run_id, sequence): the bag's count of them is by identity.
IDENTITY_TOPICS = {
    "/reentry/flight_state": "FlightState",
    "/reentry/stability": "StabilityAdvisory",
    "/reentry/modes": "ModalState",
    "/reentry/handling_qualities": "HandlingQualities",
}


@dataclass
class FileCount:
    """What a recording holds, read back from the file; ``identities[topic]``: how many times
    each (run id, sequence) of that topic is in it."""

    path: str
    counts: dict[str, int] = field(default_factory=dict)
    readable: bool = False
    finished: bool = False
    note: str = ""
    identities: dict[str, Counter] = field(default_factory=dict)
    # /diagnostics is volatile: per node, the statuses its processes published before the
    # recorder matched them (DiagStatuses), which the bag cannot hold and are not a loss
    diag_before_match: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class IdentityCount:
    """One topic of a recording against the run's states (``identity_count``)."""

    own: int  # distinct sequences of the run's states 0 .. n-1 held (the table's cell)
    duplicates: int  # extra copies of those
    foreign: int  # messages of another run
    outside: int  # the run's, with a sequence the player never published


def identity_count(identities: Counter, run_id: str, n_states: int) -> IdentityCount:
    """Match a topic's (run id, sequence) pairs with the player's states 0 .. n_states - 1."""
    own = dup = foreign = outside = 0
    for (rid, seq), n in identities.items():
        if rid != run_id:
            foreign += n
        elif 0 <= seq < n_states:
            own += 1
            dup += n - 1
        else:
            outside += n
    return IdentityCount(own, dup, foreign, outside)


class DiagStatuses:
    """Per node, the statuses a recording holds and those sent before it matched their writer.

    Each status states its own number (``diagnostics_published``, counting from 1 per process),
    so a process whose first recorded status is number k published k - 1 before the recorder
    matched it (a volatile topic delivers from the match on); a number lower than the one before
    starts a new process (a restart). A gap after the first recorded status stays a loss."""

    def __init__(self) -> None:
        self.counts: Counter[str] = Counter()
        self.before_match: Counter[str] = Counter()
        self._last: dict[str, int] = {}

    def add(self, data: bytes) -> None:
        name, number = _diag_source(data)
        self.counts[f"/diagnostics {name}"] += 1
        if number is None:
            return
        if name not in self._last or number <= self._last[name]:
            self.before_match[name] += number - 1
        self._last[name] = number


def losses(rows: list[Row]) -> list[Loss]:
    out = []
    for r in rows:
        if r.expected is not None and r.published is not None and r.published < r.expected:
            out.append(Loss(r.topic, "published", r.expected, r.published))
        # against the player's states where one answer per state is expected (the bag counts
        # them by identity), else against what was published
        ref = r.expected if r.expected is not None else r.published
        if ref is None:
            continue
        for col in COLUMNS[1:]:
            got = r.cell(col)
            if got is not None and got < ref:
                out.append(Loss(r.topic, col, ref, got))
    return out


def format_table(rows: list[Row]) -> list[str]:
    width = max(len(r.topic) for r in rows) + 2
    head = "topic".ljust(width) + "".join(f"{HEADINGS[c]:>12s}" for c in COLUMNS)
    lines = [head]
    for r in rows:
        cells = "".join(f"{'-' if r.cell(c) is None else r.cell(c):>12}" for c in COLUMNS)
        lines.append(r.topic.ljust(width) + cells + (f"   {r.note}" if r.note else ""))
    return lines


def as_json(rows: list[Row]) -> list[dict]:
    return [asdict(r) for r in rows]


# ---- reading the recordings back ----------------------------------------------------------------


def _identity(topic: str, data: bytes) -> tuple[str, int]:
    import reentry_msgs.msg as msgs
    from rclpy.serialization import deserialize_message

    try:
        msg = deserialize_message(data, getattr(msgs, IDENTITY_TOPICS[topic]))
    except Exception:  # noqa: BLE001 (bad CDR: counted as another run's)
        return ("<undecodable>", -1)
    return (msg.run_id, int(msg.sequence))


def _diag_source(data: bytes) -> tuple[str, int | None]:
    """The publishing node of a recorded /diagnostics message and its status number (None: the
    node does not number its statuses)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    msg = deserialize_message(data, DiagnosticArray)
    if not msg.status:
        return "", None
    first = msg.status[0]
    number = next((kv.value for kv in first.values if kv.key == "diagnostics_published"), "")
    return first.name, int(number) if number.isdigit() else None


def bag_counts(bag_dir: Path) -> FileCount:
    """Messages per topic in the bag, plus ``/diagnostics <node>`` per publishing node.

    A finished file is read through its index; one without footer (writer killed, disk full)
    record by record with CRCs checked, counting what its complete chunks hold (what
    ``mcap recover`` would get back)."""
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    from reentry_advisory.bag.mcap_bag import BagError, open_bag, resolve_mcap

    fc = FileCount(str(bag_dir))
    counts: Counter[str] = Counter()
    ids: dict[str, Counter] = {t: Counter() for t in IDENTITY_TOPICS}
    diag = DiagStatuses()
    try:
        mcap_path = resolve_mcap(bag_dir)
        fc.path = str(mcap_path)
    except BagError as exc:
        fc.note = str(exc)
        return fc
    try:
        bag = open_bag(mcap_path)
        for m in bag.messages(["/diagnostics", *IDENTITY_TOPICS]):
            if m.topic == "/diagnostics":
                diag.add(m.data)
            else:
                ids[m.topic][_identity(m.topic, m.data)] += 1
        counts.update(bag.counts)
        fc.readable = fc.finished = True
    except BagError as exc:  # truncated: count the complete chunks
        fc.note = str(exc).split(";")[0]
        topics: dict[int, str] = {}
        size = mcap_path.stat().st_size if mcap_path.is_file() else 0
        try:
            with open(mcap_path, "rb") as f:
                for rec in StreamReader(f, validate_crcs=True, record_size_limit=size).records:
                    if isinstance(rec, Channel):
                        topics[rec.id] = rec.topic
                    elif isinstance(rec, Message) and rec.channel_id in topics:
                        topic = topics[rec.channel_id]
                        counts[topic] += 1
                        if topic == "/diagnostics":
                            diag.add(rec.data)
                        elif topic in ids:
                            ids[topic][_identity(topic, rec.data)] += 1
            fc.readable = True
        except Exception as exc2:  # noqa: BLE001 (EndOfFile, CRC error: the tail is lost)
            fc.readable = bool(counts)
            fc.note += f"; read up to {type(exc2).__name__}"
    counts.update(diag.counts)
    fc.counts = dict(counts)
    fc.identities = ids
    fc.diag_before_match = dict(diag.before_match)
    return fc


def rrd_counts(path: Path) -> FileCount:
    """Rows per entity of the .rrd (``/recorder/<topic>``: the messages the recorder logged)."""
    fc = FileCount(str(path))
    if not path.is_file():
        fc.note = "no such file"
        return fc
    try:
        from reentry_gms.review.recording import rows_per_entity

        rows = rows_per_entity(path)
    except Exception as exc:  # noqa: BLE001 (rerun's own error types)
        fc.note = f"unreadable: {exc}"
        return fc
    fc.readable = True
    fc.counts = {("/" + k.lstrip("/")): v for k, v in rows.items()}
    return fc
