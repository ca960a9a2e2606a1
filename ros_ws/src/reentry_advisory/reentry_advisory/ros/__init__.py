"""The helper layer the suite's processes share: message conversions, QoS, parameters,
diagnostics, readiness, the node main, standby, stopping a process group."""
