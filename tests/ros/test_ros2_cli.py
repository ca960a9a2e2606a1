"""The suite driven with the real ROS 2 command line: ros2 run / launch / param / topic / service /
interface, and launch_testing (the `launch_test` command) over the launch file.

The ros2 CLI is the machine's own on a Jazzy host, else the tool overlay `make setup` builds from
../shared/ros2-cli (scripts/build_ros2_cli.sh). Without either, every test here skips with the
reason. Daemon: verbs that have it get --no-daemon, and each test stops the daemon of its domain
at teardown, so no process outlives a test.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from tests.ros.harness import ROOT, finished, piped, ros_env, wait_for_text

ROS2 = shutil.which("ros2")
LAUNCH_TEST = shutil.which("launch_test")
pytestmark = pytest.mark.skipif(
    ROS2 is None or LAUNCH_TEST is None,
    reason="no ros2 command: make setup builds it from ../shared/ros2-cli/src (or "
    "$REENTRY_ROS2_CLI_SRC), and neither a ros2 command nor those sources are on this machine",
)
PKG = "reentry_advisory"
LAUNCH_FILE = "reentry_advisory.launch.py"
# ros2 param waits this long for the node [s]; with its default 1 s a --no-daemon query said
# "Node not found" twice in loaded fresh-clone runs (discovery not done yet)
NODE_WAIT = ("--timeout", "5")
SUMMARY = re.compile(r"\[(?:/?(\w+)[./])?gms_analyzer\]:? summary: (\{.*\})")


def _share_params() -> str:
    from ament_index_python.packages import get_package_share_directory

    return str(Path(get_package_share_directory(PKG)) / "config" / "advisory.yaml")


class Cli:
    """ros2 commands on one ROS domain; background ones are stopped (and the daemon) at close."""

    def __init__(self, domain_id: int):
        self.domain_id = domain_id
        self.env = ros_env(domain_id)
        self.background: list[tuple[subprocess.Popen, Path]] = []

    def run(self, *args: str, timeout: float = 90.0) -> subprocess.CompletedProcess:
        return subprocess.run(
            [ROS2, *args], env=self.env, capture_output=True, text=True, timeout=timeout
        )

    def topic_info(self, topic: str, publishers: int = 1, subscriptions: int = 0) -> str:
        """ros2 topic info -v once it shows this many endpoints, each with its node's name (a
        --no-daemon query sees only what discovery has found so far: an endpoint can show up
        before its participant's node names, as ``_NODE_NAME_UNKNOWN_``), within 60 s. Each
        query spins 3 s for discovery: with the default spin 3-10 queries were needed."""
        deadline = time.monotonic() + 60
        while True:
            r = self.run("topic", "info", "--no-daemon", "--spin-time", "3", "-v", topic)
            counts = [
                int(x) for x in re.findall(r"(?:Publisher|Subscription) count: (\d+)", r.stdout)
            ]
            named = "_NODE_NAME_UNKNOWN_" not in r.stdout
            if (
                named
                and len(counts) == 2
                and counts[0] >= publishers
                and counts[1] >= subscriptions
            ):
                return r.stdout
            if time.monotonic() > deadline:
                raise AssertionError(f"ros2 topic info {topic}: {r.stdout}{r.stderr}")
            time.sleep(0.5)

    def start(self, log: Path, *cmd: str) -> subprocess.Popen:
        """A long-running command (ros2 run/launch) in its own session, output to log."""
        f = open(log, "w")  # noqa: SIM115 (closed with the process)
        p = subprocess.Popen(
            list(cmd), env=self.env, stdout=f, stderr=subprocess.STDOUT, start_new_session=True
        )
        f.close()
        self.background.append((p, log))
        return p

    def wait_for(self, log: Path, needle: str, timeout: float = 180.0) -> None:
        wait_for_text(log, needle, timeout)

    def close(self) -> None:
        from reentry_advisory.ros.processes import stop_process_group

        for p, _ in self.background:
            stop_process_group(p)
        subprocess.run(
            [ROS2, "daemon", "stop"], env=self.env, capture_output=True, timeout=60, check=False
        )


def _run_together(
    env: dict, *commands: list[str], timeout: float = 120.0
) -> list[subprocess.CompletedProcess]:
    """Run the commands at once (as from several terminals); their CompletedProcesses, in order."""
    procs = [piped(c, env) for c in commands]
    return [finished(p, timeout) for p in procs]


def _interrupt(p: subprocess.Popen) -> None:
    """Ctrl-C as a terminal gives it: SIGINT to the process group (ros2 run and its node)."""
    os.killpg(p.pid, signal.SIGINT)


def _tail(log: Path, n: int = 40) -> str:
    return "\n".join(log.read_text(errors="replace").splitlines()[-n:])


@pytest.fixture
def cli(domain_id):
    c = Cli(domain_id)
    yield c
    c.close()


# ---- bad input: one clear error naming the argument / parameter, non-zero exit ---------------
@pytest.mark.parametrize(
    ("arg", "says"),
    [("rtf:=fast", "rtf:='fast' is not a number"), ("rate:=0", "rate:=0 is outside")],
)
def test_launch_argument_of_wrong_type_or_range_is_one_error_naming_it(cli, arg, says):
    r = cli.run("launch", PKG, LAUNCH_FILE, arg, "record:=false", timeout=120)
    assert r.returncode != 0
    errors = [line for line in (r.stdout + r.stderr).splitlines() if "[ERROR]" in line]
    assert len(errors) == 1 and says in errors[0], r.stdout + r.stderr
    assert "process started" not in r.stdout + r.stderr  # stopped before any node ran


def test_ros2_run_with_a_parameter_out_of_range_exits_2_naming_it(cli):
    r = cli.run("run", PKG, "trajectory_player", "--ros-args", "-p", "rate_hz:=0.0", timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "rate_hz out of range" in r.stderr, r.stderr


# ---- launch_testing over the launch file ------------------------------------------------------
def test_launch_file_under_launch_testing(cli):
    """rtf:=20 (an integer literal, the documented form that used to kill the player): readiness,
    every state answered, the launch ends by itself when the player finishes, exit codes 0.
    record:=false: the recorders run under ros2 run below (rerun_recorder's exit after SIGINT
    took over launch's 20 s SIGTERM grace once on the loaded machine)."""
    r = subprocess.run(
        [
            LAUNCH_TEST,
            str(ROOT / "tests" / "ros" / "launch" / "suite_launch.py"),
            "rtf:=20",
            "end_time:=40",
            "record:=false",
        ],  # fmt: skip
        env=cli.env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    text = r.stdout + r.stderr
    assert r.returncode == 0, text[-6000:]
    assert re.search(r"Ran 1 test .*\n\s*\nOK", text) and re.search(r"Ran 3 tests", text), text


# ---- namespaces: two suites in one domain, no cross-talk --------------------------------------
def test_two_namespaced_suites_in_one_domain_do_not_cross_talk(cli, tmp_path):
    """vehicle1 plays 0-40 s (rtf:=20.0), vehicle2 1330-1370 s (rtf:=20, around the entry's P
    minimum at ~1358 s) at the same time in one domain: each analyzer answers exactly its own
    201 states and its P minimum lies in its own window."""
    windows = {"vehicle1": (0.0, 40.0, "20.0"), "vehicle2": (1330.0, 1370.0, "20")}
    logs = {}
    for ns, (t0, t1, rtf) in windows.items():
        logs[ns] = tmp_path / f"{ns}.log"
        cli.start(
            logs[ns],
            ROS2,
            "launch",
            PKG,
            LAUNCH_FILE,
            f"namespace:={ns}",
            f"rtf:={rtf}",
            f"start_time:={t0}",
            f"end_time:={t1}",
            "record:=false",
            f"out:={tmp_path / ns}",
        )  # fmt: skip  (each suite its own --out: a second run on one --out is refused)
    for p, log in cli.background:
        assert p.wait(timeout=400) == 0, _tail(log)
    for ns, (t0, t1, _) in windows.items():
        text = logs[ns].read_text()
        m = SUMMARY.search(text)
        assert m, _tail(logs[ns])
        doc = json.loads(m.group(2))
        assert doc["counters"]["states_received"] == 201, (ns, doc)
        assert t0 <= doc["p_min_time"] <= t1, (ns, doc)
        assert f"[{ns}.trajectory_player]" in text or f"[{ns}/trajectory_player]" in text


# ---- ros2 run of every executable, param, topic, service, interface ---------------------------
def test_ros2_run_suite_with_param_topic_service_and_interface_verbs(cli, tmp_path):
    params = _share_params()
    common = ["--ros-args", "--params-file", params, "-p", "use_sim_time:=true"]
    logs = {n: tmp_path / f"{n}.log" for n in ("gms_analyzer", "hq_monitor", "player", "mcap")}
    bag = tmp_path / "bag"
    analyzer = cli.start(logs["gms_analyzer"], ROS2, "run", PKG, "gms_analyzer", *common)
    monitor = cli.start(logs["hq_monitor"], ROS2, "run", PKG, "hq_monitor", *common)
    recorder = cli.start(
        logs["mcap"], ROS2, "run", PKG, "mcap_recorder", *common, "-p", f"output_path:={bag}"
    )
    player = cli.start(
        logs["player"], ROS2, "run", PKG, "trajectory_player", *common,
        "-p", "start_paused:=true", "-p", "exit_at_end:=true", "-p", "end_time:=240.0",
        "-p", "rate_hz:=5.0", "-p", "real_time_factor:=10.0",
        "-p", "wait_for_ready:=[gms_analyzer,hq_monitor]",
    )  # fmt: skip
    cli.wait_for(logs["player"], "(paused)")

    # describe: description, range, read-only; and get. Then the ones rejected with the
    # reason (out of range or read-only), the node running on. Each group at once.
    param = (ROS2, "param")
    on_player = ("--no-daemon", *NODE_WAIT, "/trajectory_player")
    r, got = _run_together(
        cli.env,
        [*param, "describe", *on_player, "real_time_factor", "trajectory_file"],
        [*param, "get", *on_player, "real_time_factor"],
    )
    assert r.returncode == 0, r.stderr
    assert "Description: [-] mission seconds per wall second" in r.stdout, r.stdout
    assert "Min value: 0.01" in r.stdout and "Max value: 10000.0" in r.stdout, r.stdout
    assert re.search(r"trajectory_file\n(?:.*\n)*?\s+Read only: true", r.stdout), r.stdout
    assert "Double value is: 10.0" in got.stdout, got.stdout + got.stderr
    refused = [
        ("real_time_factor", "-5.0", "out of range"),
        ("rate_hz", "0.0", "out of range"),
        ("trajectory_file", "/etc/passwd", "read-only"),
    ]
    done = _run_together(cli.env, *([*param, "set", *on_player, n, v] for n, v, _ in refused))
    for (_, _, reason), r in zip(refused, done, strict=True):
        said = r.stdout + r.stderr
        assert "Setting parameter failed" in said and reason in said, said
    assert player.poll() is None, _tail(logs["player"])
    r = cli.run("param", "get", *on_player, "real_time_factor")
    assert "Double value is: 10.0" in r.stdout, r.stdout

    # a valid runtime change takes effect: 5 Hz at rtf 20 -> ~100 flight states per wall second
    r = cli.run("param", "set", *on_player, "real_time_factor", "20.0")
    assert "Set parameter successful" in r.stdout, r.stdout + r.stderr
    cli.wait_for(logs["player"], "real-time factor 20 from t = 0.000 s")

    # QoS as documented (README Topics): the plan latched, the streams reliable
    info = cli.topic_info("/reentry/plan")
    pub = info.split("Subscription count")[0]
    assert "TRANSIENT_LOCAL" in pub and "RELIABLE" in pub, info
    info = cli.topic_info("/reentry/flight_state")
    pub = info.split("Subscription count")[0]
    assert "Node name: trajectory_player" in pub and "RELIABLE" in pub, info
    assert "VOLATILE" in pub, info

    # the player holds until both report the plan analysed (wait_for_ready); then resume it
    for n in ("gms_analyzer", "hq_monitor"):
        cli.wait_for(logs[n], "plan analysed")
    hz_log = tmp_path / "hz.log"
    hz = cli.start(hz_log, ROS2, "topic", "hz", "/reentry/flight_state", "--window", "200")
    cli.topic_info("/reentry/flight_state", subscriptions=3)  # analyzer, recorder, topic hz
    r = cli.run("service", "call", "/trajectory_player/resume", "std_srvs/srv/Trigger")
    assert "success=True" in r.stdout, r.stdout + r.stderr
    cli.wait_for(logs["player"], "started at t =")
    cli.wait_for(hz_log, "average rate", timeout=60)
    time.sleep(3.0)
    _interrupt(hz)
    hz.wait(timeout=30)
    rates = [float(x) for x in re.findall(r"average rate: ([\d.]+)", hz_log.read_text())]
    assert rates and 60.0 < rates[-1] < 140.0, hz_log.read_text()

    assert player.wait(timeout=200) == 0, _tail(logs["player"])
    assert "answered all 1201 states" in logs["player"].read_text(), _tail(logs["player"])
    for p in (analyzer, monitor, recorder):
        _interrupt(p)
    for p, name in ((analyzer, "gms_analyzer"), (monitor, "hq_monitor"), (recorder, "mcap")):
        assert p.wait(timeout=120) == 0, _tail(logs[name])

    # bag_replay and rerun_recorder through ros2 run, on the bag just recorded
    rrd = tmp_path / "review.rrd"
    rerun = cli.start(
        tmp_path / "rerun.log", ROS2, "run", PKG, "rerun_recorder", "--ros-args",
        "-p", "use_sim_time:=true", "-p", f"output_path:={rrd}",
    )  # fmt: skip
    cli.wait_for(tmp_path / "rerun.log", "logging the review")
    r = cli.run("run", PKG, "bag_replay", "--ros-args", "-p", f"bag:={bag}", "-p", "rate:=40.0",
                "-p", "topics:=[/reentry/stability,/reentry/modes,/reentry/handling_qualities]",
                "-p", "wait_for_subscribers:=1", timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    _interrupt(rerun)
    assert rerun.wait(timeout=120) == 0, _tail(tmp_path / "rerun.log")
    assert re.search(r"1201 /?(reentry/)?stability", (tmp_path / "rerun.log").read_text()), _tail(
        tmp_path / "rerun.log"
    )

    # the suite's CLI is not a package executable (only the nodes are): bin/reentry-advisory
    r = subprocess.run(
        [str(ROOT / "bin" / "reentry-advisory"), "--help"],
        env=cli.env, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 0 and "launch" in r.stdout, r.stdout + r.stderr


def test_interface_show_gives_the_documented_fields(cli):
    r = cli.run("interface", "show", "reentry_msgs/msg/FlightState")
    assert r.returncode == 0, r.stderr
    for field in (
        "float64 mission_time",
        "float64 altitude",
        "float64 latitude",
        "uint32 sequence",
    ):
        assert field in r.stdout, r.stdout
    r = cli.run("interface", "package", "reentry_msgs")
    assert "reentry_msgs/msg/StabilityAdvisory" in r.stdout and "reentry_msgs/srv/Seek" in r.stdout


def test_pkg_executables_are_the_node_executables_only(domain_id):
    """`ros2 pkg executables reentry_advisory` lists the nodes, not the suite's CLI (which is
    bin/reentry-advisory, `python -m reentry_advisory.cli`)."""
    text = (ROOT / "ros_ws" / "src" / PKG / "setup.py").read_text()
    nodes = re.findall(r'^\s+"(\w+)": "reentry_advisory\.[\w.]+:main",$', text, re.M)
    assert len(nodes) == 7, text
    p = Cli(domain_id).run("pkg", "executables", PKG)
    assert p.returncode == 0, p.stderr
    listed = sorted(line.split()[1] for line in p.stdout.splitlines() if line.strip())
    assert listed == sorted(nodes) and PKG not in listed, p.stdout


def _echo_once(cli: Cli, topic: str, msg_type: str) -> subprocess.Popen:
    return subprocess.Popen(
        [ROS2, "topic", "echo", "--once", topic, msg_type],
        env=cli.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip


def _first_stamp(text: str) -> float:
    """The first ``sec:``/``nanosec:`` pair of a ``ros2 topic echo`` YAML document [s]."""
    m = re.search(r"\bsec: (-?\d+)\s+nanosec: (\d+)", text)
    assert m, text
    return int(m.group(1)) + 1e-9 * int(m.group(2))


def test_diagnostics_is_volatile_and_echo_once_shows_a_current_status(cli, tmp_path):
    """/diagnostics as ROS 2 tools expect (diagnostic_updater's profile): its writer VOLATILE in
    ``ros2 topic info -v``, and ``ros2 topic echo --once`` gets the next status, stamped near
    /clock, not the oldest kept one (transient-local gave stamp ~0 with /clock at 223 s). The
    player runs at rtf 5 for ~12 s of wall time first: 12 statuses behind the current one."""
    rtf, period = 5.0, 1.0
    log = tmp_path / "player.log"
    player = cli.start(
        log, ROS2, "run", PKG, "trajectory_player", "--ros-args", "-p", "use_sim_time:=true",
        "-p", f"real_time_factor:={rtf}", "-p", f"diagnostics_period_s:={period}",
        "-p", "start_time:=100.0",
    )  # fmt: skip
    cli.wait_for(log, "started at t =")
    info = cli.topic_info("/diagnostics")
    pub = info.split("Subscription count")[0]
    assert "Node name: trajectory_player" in pub, info
    assert re.search(r"Durability: VOLATILE", pub) and "TRANSIENT_LOCAL" not in pub, info
    assert "Reliability: RELIABLE" in pub, info
    time.sleep(12.0)
    diag = _echo_once(cli, "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
    clock = _echo_once(cli, "/clock", "rosgraph_msgs/msg/Clock")
    d_out, _ = diag.communicate(timeout=60)
    c_out, _ = clock.communicate(timeout=60)
    assert diag.returncode == 0 and clock.returncode == 0, d_out + c_out
    t_diag, t_clock = _first_stamp(d_out), _first_stamp(c_out)
    # both echoes start together; the next status is at most one period (plus the echo's own
    # start-up, ~2 s wall) after the next /clock: rtf * (period + 2 s) of mission time apart
    assert abs(t_diag - t_clock) <= rtf * (period + 2.0), (t_diag, t_clock, d_out)
    assert t_diag > 100.0 + rtf * 6.0, (t_diag, d_out)  # not one of the first statuses
    assert player.poll() is None, _tail(log)


# ---- the docs' ros2 commands, as printed -------------------------------------------------------
DOC_BLOCKS = (("docs/nodes.md", "### With the ros2 command line"),
              ("README.md", "## With the ros2 command line"))  # fmt: skip
NOT_QUERIES = ("ros2 launch", "ros2 topic hz")  # tested above (launch, the hz of a played entry)


def _doc_commands(path: str, heading: str) -> list[str]:
    """The commands of the first code block under ``heading``: continuation lines joined,
    comments and `source` lines dropped."""
    text = (ROOT / path).read_text()
    block = text[text.index(heading) :].split("```", 2)[1].split("\n", 1)[1]
    joined = block.replace("\\\n", " ")
    commands = []
    for line in joined.splitlines():
        cmd = re.sub(r"\s+#.*$", "", line).strip()
        if cmd and not cmd.startswith(("#", "source ")):
            commands.append(cmd)
    return commands


def _check_query(cmd: str, r: subprocess.CompletedProcess) -> None:
    """What each printed query must show against the three nodes (the comment's promise)."""
    said = r.stdout + r.stderr
    assert r.returncode == 0, f"{cmd}: exit {r.returncode}\n{said}"
    if " node list" in cmd:
        for n in ("/gms_analyzer", "/hq_monitor", "/trajectory_player"):
            assert n in r.stdout.split(), f"{cmd}: {n} missing\n{said}"
    elif " node info" in cmd:
        subs = r.stdout.split("Publishers:")[0]
        assert "/reentry/flight_state: reentry_msgs/msg/FlightState" in subs, f"{cmd}\n{said}"
        assert "/reentry/stability: reentry_msgs/msg/StabilityAdvisory" in r.stdout, said
    elif " topic info" in cmd:
        assert "Publisher count: 1" in r.stdout, f"{cmd}\n{said}"
        assert "Subscription count: 2" in r.stdout, f"{cmd}: analyzer and monitor\n{said}"
        assert "TRANSIENT_LOCAL" in r.stdout and "RELIABLE" in r.stdout, said
    elif " param describe" in cmd:
        assert "Description: [-] mission seconds per wall second" in r.stdout, said
        assert "Min value: 0.01" in r.stdout, said
    elif " param set" in cmd:
        assert "Set parameter successful" in r.stdout, said
    elif " interface show" in cmd:
        assert "float64 mission_time" in r.stdout, said


def test_the_docs_ros2_commands_work_as_printed(cli, tmp_path):
    """The ros2 lines of docs/nodes.md and the README, run through bash as printed: the three
    `ros2 run` lines start the nodes (the player also paused, so that it stays for the
    queries), then every distinct query line of both blocks, all at once (as from several
    terminals: each --spin-time query spends its 5 s whatever it finds). --no-daemon queries
    with the default 0.5 s spin had seen 1 of the 3 nodes, and `ros2 param describe` with its
    default 1 s wait for the node once said "Node not found" in a CI-like run; the printed ones
    wait up to 5 s for discovery (--spin-time 5, --timeout 5)."""
    blocks = {path: _doc_commands(path, heading) for path, heading in DOC_BLOCKS}
    assert blocks["docs/nodes.md"][:4] == blocks["README.md"][:4], "the two blocks start alike"
    setup, runs = blocks["docs/nodes.md"][0], []
    assert setup.startswith("P=$(ros2 pkg prefix reentry_advisory)")
    for cmd in blocks["docs/nodes.md"][1:]:
        if cmd.startswith("ros2 run"):
            runs.append(cmd.removesuffix("&").strip())
    assert [c.split()[3] for c in runs] == ["gms_analyzer", "hq_monitor", "trajectory_player"]
    logs = {}
    for cmd in runs:
        node = cmd.split()[3]
        logs[node] = tmp_path / f"{node}.log"
        extra = " -p start_paused:=true" if node == "trajectory_player" else ""
        cli.start(logs[node], "bash", "-c", f"{setup}; exec {cmd}{extra}")
    for node in ("gms_analyzer", "hq_monitor"):
        cli.wait_for(logs[node], "plan analysed")
    queries = list(
        dict.fromkeys(
            c
            for cmds in blocks.values()
            for c in cmds
            if c.startswith("ros2 ") and not c.startswith(("ros2 run", *NOT_QUERIES))
        )
    )
    assert any(" node info" in q for q in queries) and any(" topic info" in q for q in queries)
    done = _run_together(cli.env, *(["bash", "-c", f"{setup}; {cmd}"] for cmd in queries))
    for cmd, r in zip(queries, done, strict=True):
        _check_query(cmd, r)
