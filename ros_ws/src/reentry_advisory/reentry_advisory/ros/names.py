"""Topic names of the suite seen from a node's namespace (ROS 2 relative names)."""


def relative_name(topic: str) -> str:
    """/reentry/plan -> reentry/plan, so a recorder or replay in /vehicle1 uses
    /vehicle1/reentry/plan (in the root namespace: the same name). Bags keep the suite's names.
    /rosout is global in ROS 2 and stays absolute."""
    return topic if topic == "/rosout" else topic.lstrip("/")
