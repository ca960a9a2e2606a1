"""The recorders (MCAP bag, Rerun review) and the runtime they share: the suite's topics, their
recording QoS, the drain on stop."""
