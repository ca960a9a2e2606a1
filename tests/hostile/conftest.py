"""Hostile-input and fault tests: real files, real processes, real DDS. They need the
built workspace and the environment of scripts/env.sh, as the ROS integration tests do, and
use the same fixtures (domain_id, ros)."""

import pytest

from tests.ros.conftest import _require_ros_env, domain_id, ros  # noqa: F401 (the same fixtures)


def pytest_collection_modifyitems(items):
    for item in items:
        if "tests/hostile/" in str(item.fspath):
            item.add_marker(pytest.mark.ros)
