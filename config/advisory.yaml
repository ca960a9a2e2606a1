# ROS 2 parameters of the reentry advisory nodes, passed as `--ros-args --params-file
# config/advisory.yaml` (installed as share/reentry_advisory/config/advisory.yaml). One section per
# node name under `/**/`, so a node in any namespace (__ns:=/vehicle1) gets its section.
# Units: SI, times in mission seconds unless stated. Documented in docs/nodes.md.
/**/trajectory_player:
  ros__parameters:
    trajectory_file: ""          # a CSV or a shipped name; "" = ghame_min_heat (config/trajectories/ghame_min_heat.csv)
    rate_hz: 5.0                 # flight states per mission second (interpolated; make run: 5 Hz)
    real_time_factor: 100.0      # mission seconds per wall second (make run: the 1964 s entry in ~20 s)
    start_time: 0.0              # [s] first mission time played
    end_time: -1.0               # [s] last mission time played (-1 = end of the file)
    loop: false
    start_paused: false          # the launcher sets true and resumes once every node is ready
    exit_at_end: false           # the launcher sets true
    min_subscribers: 0           # hold the first sample until this many flight-state subscribers match
    clock_max_hz: 100.0          # [Hz wall] most /clock messages per wall second (every state at 1x 10 Hz)
    diagnostics_period_s: 1.0    # [s wall]

/**/gms_analyzer:
  ros__parameters:
    # Stability model (docs/stability.md "Model variants"): sixdof (default) = the modes of the
    # Jacobian of GHAME's nonlinear 6-DOF rigid body about the trimmed, banked reference, altitude
    # a state; no Level where the elevon cannot trim (reported "untrimmable"). consistent = the
    # old 4-state models (actual dynamic pressure, Cm = 0 by decree, V^2/r, Ixz, no altitude, no
    # bank); thesis = the thesis' App. A as printed, kept for the reproduction. The hq_monitor
    # must use the same model.
    model: sixdof
    look_ahead: plan             # plan (the thesis' assumption) | predictor (3-DOF from the current state)
    window_past_s: 30.0          # [s] the bar graph's past (thesis Sec. 4.5)
    window_future_s: 60.0        # [s] the bar graph's future
    window_step_s: 1.0           # [s] bar spacing: -30, -29, ..., 0, ..., +60 (91 bars)
    predictor_period_s: 1.0      # [s] at most one prediction per this much mission time
    predictor_dt_s: 1.0          # [s] output spacing of the predicted trajectory
    max_batch: 100               # states analysed in one batch when the node has fallen behind
    queue_depth: 10000           # flight-state reader queue (a starved node lags instead of losing)
    summary_file: ""             # JSON at exit: P minimum and its time, counters (the launcher sets one)
    diagnostics_period_s: 1.0    # [s wall]
    dispersion_summary: ""       # summary.json of `reentry-gms dispersion` of the plan: 5-95 % P band per bar, P(Level >= 3) ahead

/**/hq_monitor:
  ros__parameters:
    model: sixdof                # sixdof | consistent | thesis: as gms_analyzer (the plan's predicted regions)
    debounce_s: 1.0              # [s] a Level-3-or-worse state change needs this long on consecutive samples
    look_ahead_s: 60.0           # [s] predicted regions from the plan within this horizon
    summary_file: ""             # JSON summary written at exit ("" = none; the launcher sets one)
    queue_depth: 10000           # modes reader queue
    diagnostics_period_s: 1.0    # [s wall]
    dispersion_summary: ""       # summary.json of `reentry-gms dispersion` of the plan: P(Level >= 3) within look_ahead_s

# Recorders (docs/recording.md). output_path is not set here: the launcher passes it with -p
# (bag folder <out>/reentry_advisory and <out>/reentry_advisory.rrd).
/**/mcap_recorder:
  ros__parameters:
    flush_interval: 1.0          # [s wall] chunk finished + file flushed this often (a SIGKILL loses at most this)
    compression: zstd            # zstd | lz4 | none (per chunk, as rosbag2's MCAP plugin)
    chunk_size: 1048576          # [bytes] uncompressed chunk size before a chunk is written anyway
    overwrite: true              # replace a bag already in output_path

/**/rerun_recorder:
  ros__parameters:
    cockpit_period_s: 1.0        # [s mission] cockpit bars + readout at most this often (0 = every step)
    cockpit_p_ref: 0.5           # [-] bar graph base: bars show P - cockpit_p_ref (a display reference, not a criterion)
    flush_interval: 1.0          # [s wall] buffered series sent to the .rrd this often
