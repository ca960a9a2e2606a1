"""The Foxglove layout of the suite (built with foxglove-sdk's ``foxglove.layouts``), no ROS.

Shipped as ``config/foxglove/reentry_advisory_layout.json`` (``python -m
reentry_advisory.live.foxglove_layout > config/foxglove/reentry_advisory_layout.json``; a test keeps
the file equal to ``layout()``). It works on a recorded bag (open the .mcap in Foxglove) and on
the live server of ``reentry-advisory launch --foxglove`` alike (the same topics):

- cockpit: P now and the window minimum (Eq. 4.29, /reentry/stability) with P = 0 marked, an
  indicator "stable / P <= 0", and the cockpit window itself: P of the latest advisory's 91 bars
  against their time relative to now (-30 s .. +60 s), as steps;
- Levels per mode and overall (/reentry/handling_qualities, 1..3 MIL-F-8785C Level, 4 worse
  than Level 3) as state transitions;
- flight state (/reentry/flight_state): altitude, speed, Mach, dynamic pressure, load factor,
  heat rate (SI, as published), alpha and bank in degrees (FoxQL ``.degrees()`` of the published
  radians: degrees are what people read angles in);
- map: /reentry/fix (sensor_msgs/NavSatFix);
- log (/rosout) and the suite's /diagnostics.
"""

from __future__ import annotations

import json
import sys

import foxglove.layouts as fl

from reentry_gms.stability.modes import MODE_NAMES

MODES = MODE_NAMES
LEVEL_STATES = fl.StateTransitionsDiscreteCustomStates(
    states=[
        fl.StateTransitionsDiscreteCustomState(value=str(v), label=lab, color=c)
        for v, lab, c in (
            (0, "not assessed", "#9e9e9e"),
            (1, "Level 1", "#2e7d32"),
            (2, "Level 2", "#f9a825"),
            (3, "Level 3", "#e53935"),
            (4, "worse than Level 3", "#8e0000"),
        )
    ]
)


def _plot(title: str, series: list[tuple[str, str]], **config) -> fl.PlotPanel:
    return fl.PlotPanel(
        title=title,
        config=fl.PlotConfig(
            paths=[fl.PlotSeries(value=v, label=lab) for v, lab in series],
            show_legend=True,
            **config,
        ),
    )


def _split(direction: str, *items: tuple[float, object]) -> fl.SplitContainer:
    return fl.SplitContainer(
        direction=direction, items=[fl.SplitItem(proportion=p, content=c) for p, c in items]
    )


def layout() -> fl.Layout:
    st = "/reentry/stability"
    hq = "/reentry/handling_qualities"
    fs = "/reentry/flight_state"
    cockpit = _plot(
        "Cockpit: P [-] now and min P in the window (Eq. 4.29); P = 0 is its second-order "
        "boundary (the verdict is from the roots)",
        [(f"{st}.p", "P now"), (f"{st}.window_min_p", "min P in the window")],
        min_y_value=-0.25,
        max_y_value=1.25,
        y_axis_label="P [-]",
    )
    window = fl.PlotPanel(
        title="Cockpit window: P [-] of the latest advisory, -30 s .. +60 s from now",
        config=fl.PlotConfig(
            paths=[
                fl.PlotSeries(
                    value=f"{st}.window_p[:]",
                    label="P (history, now, plan/predictor)",
                    line_interpolation="step",
                    time_range="latest",
                )
            ],  # fmt: skip
            x_axis_val="currentCustom",
            x_axis_path=fl.PlotXAxisPath(value=f"{st}.window_time[:]"),
            x_axis_label="time from now [s]",
            y_axis_label="P [-]",
            min_x_value=-30.0,
            max_x_value=60.0,
            show_legend=True,
        ),
    )
    stable = fl.IndicatorPanel(
        title="P now",
        config=fl.IndicatorConfig(
            path=f"{st}.p",
            style="background",
            rules=[fl.IndicatorRule(raw_value="0", operator="<=", color="#e53935", label="P <= 0")],
            fallback_color="#2e7d32",
            fallback_label="stable (P > 0)",
        ),
    )
    levels = fl.StateTransitionsPanel(
        title="Handling-quality Level per mode (MIL-F-8785C; 4 = worse than Level 3)",
        config=fl.StateTransitionsConfig(
            paths=[
                fl.StateTransitionsSeries(
                    value=f'{hq}.modes[:]{{name=="{m}"}}.level',
                    label=m.replace("_", " "),
                    custom_states=LEVEL_STATES,
                )
                for m in MODES
            ]
            + [
                fl.StateTransitionsSeries(
                    value=f"{hq}.overall_level", label="overall", custom_states=LEVEL_STATES
                )
            ],
            show_legend=True,
        ),
    )
    flight = _split(
        "column",
        (1, _plot("altitude [m]", [(f"{fs}.altitude", "altitude [m]")])),
        (1, _plot("speed [m/s]", [(f"{fs}.speed", "speed [m/s]")])),
        (1, _plot("Mach [-]", [(f"{fs}.mach", "Mach [-]")])),
        (1, _plot("dynamic pressure [Pa]", [(f"{fs}.dynamic_pressure", "q [Pa]")])),
        (
            1,
            _plot(
                "alpha, bank [deg]",
                [(f"{fs}.alpha.degrees()", "alpha [deg]"), (f"{fs}.bank.degrees()", "bank [deg]")],
            ),
        ),
        (1, _plot("load factor [g]", [(f"{fs}.load_factor", "n [g]")])),
        (1, _plot("stagnation heat rate [W/m^2]", [(f"{fs}.heat_rate", "heat rate [W/m^2]")])),
    )
    ground = fl.MapPanel(
        title="Ground track (/reentry/fix, sensor_msgs/NavSatFix)",
        config=fl.MapConfig(
            follow_topic="/reentry/fix",
            topic_config={"/reentry/fix": fl.MapTopicSettings(history_mode="all")},
        ),
    )
    log = fl.LogPanel(title="Log (/rosout)", config=fl.LogConfig(topic_to_render="/rosout"))
    diag = fl.DiagnosticsSummaryPanel(
        title="Diagnostics", config=fl.DiagnosticsSummaryConfig(topic_to_render="/diagnostics")
    )
    left = _split(
        "column",
        (3, _split("row", (4, cockpit), (1, stable))),
        (3, window),
        (3, levels),
        (2, _split("row", (1, log), (1, diag))),
    )
    return fl.Layout(content=_split("row", (3, left), (2, flight), (2, ground)))


def layout_json() -> str:
    """The layout as pretty JSON (what the shipped file holds)."""
    return json.dumps(json.loads(layout().to_json()), indent=2) + "\n"


if __name__ == "__main__":
    sys.stdout.write(layout_json())
