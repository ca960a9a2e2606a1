"""The run's supervision inside launch: start order, readiness, warm standby, liveness, the
ordered stop and the accounting."""
