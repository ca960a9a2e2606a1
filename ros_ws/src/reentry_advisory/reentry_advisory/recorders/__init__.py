"""The recorders (MCAP bag, Rerun review) and the runtime they share: the suite's topics, their
recording QoS, the drain on stop. The review they log is the core's ``reentry_gms.review``."""
